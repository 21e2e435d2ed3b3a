//! A broker that holds more sites than a viewer follows ([`MAX_SITES`]) cannot hide the site
//! a user names: `--site` subscribes to that site alone; the viewer of every site says how
//! many it did not show.

use crate::mqtt::mosquitto::{Mosquitto, fresh_dir};
use pns_station::mqtt::watch::{MAX_SITES, Watcher};
use std::time::{Duration, Instant};

#[test]
fn a_named_site_is_shown_however_many_sites_the_broker_holds() {
    let dir = fresh_dir("many-sites");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let client = broker.publishing_client("hand", 64);
    let wearer = |site: &str| {
        serde_json::json!({"v": 1, "site": site, "id": 1, "name": format!("{site} A")}).to_string()
    };
    // More fake sites than the cap, then the real one.
    for k in 0..MAX_SITES + 20 {
        let site = format!("fake-{k:04}");
        client
            .publish(
                format!("pns/{site}/wearers/1/state"),
                rumqttc::QoS::AtLeastOnce,
                true,
                wearer(&site),
            )
            .expect("publish");
    }
    client
        .publish(
            "pns/wing-b/wearers/1/state",
            rumqttc::QoS::AtLeastOnce,
            true,
            wearer("wing-b"),
        )
        .expect("publish");
    // Every site's viewer: full, and says so.
    let mut all = Watcher::start(&broker.url(), None, None).expect("viewer");
    let until = Instant::now() + Duration::from_secs(30);
    while all.sites_over_cap == 0 {
        assert!(
            Instant::now() < until,
            "{} sites, none refused",
            all.sites.len()
        );
        all.poll();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(all.sites.len(), MAX_SITES);
    let said = all.summary(None, 0.0);
    assert!(
        said["warning"]
            .as_str()
            .is_some_and(|w| w.contains("--site")),
        "{}",
        said["warning"]
    );
    // The named site's viewer: that site, at once, and nothing else.
    let mut one = Watcher::start_for(&broker.url(), None, None, Some("wing-b")).expect("viewer");
    let until = Instant::now() + Duration::from_secs(10);
    while !one.sites.contains_key("wing-b") {
        assert!(Instant::now() < until, "wing-b never shown");
        one.poll();
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    one.poll();
    assert_eq!(one.sites.len(), 1);
    assert_eq!(one.sites_over_cap, 0);
    let s = one.summary(Some("wing-b"), 0.0);
    assert_eq!(s["wearers"][0]["name"], "wing-b A", "{s}");
}
