//! The broker as an attacker uses it (a real Mosquitto with a password file and an ACL, or
//! open to anyone): an open broker refused unless the user says so; forged alerts, events
//! and acknowledgements refused and counted when the site has a key; 10 MB retained
//! messages on every topic station and viewer subscribe to, dropped and counted, both
//! staying connected; 100,000 forged events and acknowledgements leaving what is held
//! within its caps.

use std::path::Path;
use std::time::{Duration, Instant};

use pns_station::mqtt::BrokerUrl;
use pns_station::mqtt::sign::Bad;
use pns_station::mqtt::watch::Watcher;
use rumqttc::QoS;
use serde_json::json;

use crate::mqtt::mosquitto::{Mosquitto, fresh_dir};
use crate::mqtt::{publisher, run_until, station, watch_summary};

const SITE: &str = "demo-alerts-day";

/// A key file with one new key for `site`, made as docs/mqtt.md says
/// (`pns-station broker-key SITE`); the URL option naming it.
fn key_file(dir: &Path, name: &str, site: &str) -> String {
    let out = crate::util::station_command()
        .args(["broker-key", site])
        .output()
        .expect("broker-key");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = String::from_utf8(out.stdout).expect("text");
    let secret = line
        .trim()
        .strip_prefix(&format!("{site} "))
        .expect("SITE SECRET");
    assert_eq!(secret.len(), 64, "{line}");
    let p = dir.join(name);
    std::fs::write(&p, format!("# the site's key\n{line}")).expect("key file");
    format!("&key_file={}", p.display())
}

/// A broker with users and the ACL of docs/mqtt.md: each station writes its own subtree
/// (its user is its site's topic name), viewers read all and write acknowledgements only;
/// `intruder` may publish anywhere (an ACL written too wide, or a viewer's password stolen).
fn broker_with_acl(dir: &Path) -> Mosquitto {
    let passwords = dir.join("passwords");
    for (i, (u, p)) in [
        (SITE, "station-pw"),
        ("nurse", "nurse-pw"),
        ("intruder", "x-pw"),
    ]
    .into_iter()
    .enumerate()
    {
        let mut c = std::process::Command::new("mosquitto_passwd");
        if i == 0 {
            c.arg("-c");
        }
        let ok = c.arg("-b").arg(&passwords).args([u, p]).status();
        assert!(ok.expect("mosquitto_passwd").success());
    }
    // As docs/mqtt.md gives it.
    std::fs::write(
        dir.join("acl"),
        "# stations: the user is the site's topic name\n\
         pattern readwrite pns/%u/#\n\
         user nurse\ntopic read pns/#\ntopic write pns/+/ack\n\
         user intruder\ntopic readwrite pns/#\n",
    )
    .expect("acl");
    Mosquitto::start(
        dir,
        &format!(
            "allow_anonymous false\npassword_file {}\nacl_file {}",
            passwords.display(),
            dir.join("acl").display()
        ),
        "",
    )
}

#[test]
fn an_open_broker_is_refused_unless_the_user_says_so_and_no_password_is_on_a_command_line() {
    let dir = fresh_dir("open");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let anonymous = format!("mqtt://127.0.0.1:{}", broker.port);
    let mut url = BrokerUrl::parse(&anonymous).expect("url");
    let e = Watcher::start(&url, None, None).err().expect("refused");
    assert!(
        e.contains("no login") && e.contains("--insecure-broker"),
        "{e}"
    );
    url.insecure = true;
    assert!(Watcher::start(&url, None, None).is_ok());
    // The command line: one line and exit 2, for the viewer and the station.
    for args in [
        vec!["watch", &anonymous, "--summary", "--seconds", "1"],
        vec![
            "serve",
            "--port",
            "/dev/null",
            "--mqtt",
            &anonymous,
            "--seconds",
            "1",
        ],
    ] {
        let out = crate::util::station_command()
            .args(&args)
            .env("XDG_CONFIG_HOME", dir.join("config"))
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("--insecure-broker"), "{args:?}: {err}");
    }
    // A password in the URL is refused, and never repeated.
    let out = crate::util::station_command()
        .args([
            "watch",
            &format!("mqtt://nurse:hunter22@127.0.0.1:{}", broker.port),
        ])
        .args(["--summary", "--seconds", "1"])
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("password_file") && !err.contains("hunter22"),
        "{err}"
    );
}

#[test]
fn with_the_sites_key_forged_alerts_and_acknowledgements_are_refused_and_counted() {
    let dir = fresh_dir("forged");
    let broker = broker_with_acl(&dir);
    let key = key_file(&dir, "site.key", SITE);
    let mut s = station(&dir, 3.5 * 3600.0);
    let mut p = publisher(broker.url_as(SITE, "station-pw", &key), &s, &dir);
    let mut w =
        Watcher::start(&broker.url_as("nurse", "nurse-pw", &key), None, None).expect("viewer");
    "Nurse Ada".clone_into(&mut w.caregiver);
    run_until(
        &mut s,
        &mut p,
        &mut w,
        20.0,
        "signed state and events",
        |_, p, w| {
            p.waiting() == 0
                && w.sites.get(SITE).is_some_and(|v| v.wearers.len() == 4)
                && !w.alerts().is_empty()
        },
    );
    assert_eq!(w.guard.refused_total(), 0, "{}", w.trust_words());
    assert!(
        !w.trust_words().contains("not checked"),
        "{}",
        w.trust_words()
    );
    let real_alerts = w.alerts().len();

    // The ACL: a viewer's user cannot publish an event (Mosquitto drops it without a word).
    let nurse = broker.client_as("nurse-forger", 10, Some(("nurse", "nurse-pw")));
    let forged_alert = |n: u64| {
        json!({"v":1,"site":SITE,"id":format!("{SITE}/raised/forged-{n}"),"event":"raised",
               "t_unix_s":1.0e9,"published_unix_s":pns_station::mqtt::now_unix_s(),
               "alert":{"key":{"kind":"inactivity","subject":{"wearer":1},"raised_ms":n},
                        "kind":"inactivity","urgent":true,"wearer":1,
                        "text":"Mrs Kim: FORGED","raised_unix_s":1.0e9}})
        .to_string()
    };
    nurse
        .publish(
            format!("pns/{SITE}/events"),
            QoS::AtLeastOnce,
            false,
            forged_alert(1),
        )
        .expect("sent");
    // Anyone the broker lets publish, without the key: unsigned, and signed with another key.
    let intruder = broker.client_as("intruder", 10, Some(("intruder", "x-pw")));
    let other =
        pns_station::mqtt::sign::Keys::parse(Path::new("other"), &format!("* {}", "0".repeat(32)))
            .expect("keys");
    let events = format!("pns/{SITE}/events");
    intruder
        .publish(&events, QoS::AtLeastOnce, false, forged_alert(2))
        .expect("sent");
    let wrong = other.sign(SITE, &events, forged_alert(3).into_bytes());
    intruder
        .publish(&events, QoS::AtLeastOnce, false, wrong)
        .expect("sent");
    // A forged acknowledgement of a real alert, unsigned.
    let open = w
        .alerts()
        .into_iter()
        .find(|a| a.site == SITE && !a.acknowledged())
        .expect("an open alert")
        .clone();
    let ack = json!({"v":1,"key":open.alert["key"],"by":"Nurse Ada","t_unix_s":1.0});
    intruder
        .publish(
            format!("pns/{SITE}/ack"),
            QoS::AtLeastOnce,
            false,
            ack.to_string(),
        )
        .expect("sent");
    run_until(
        &mut s,
        &mut p,
        &mut w,
        20.0,
        "the forgeries refused",
        |_, p, w| w.guard.refused_total() >= 2 && p.guard.refused_total() >= 1,
    );
    // Give the nurse's event, had the broker let it through, time to arrive too.
    let until = Instant::now() + Duration::from_secs(1);
    while Instant::now() < until {
        run_until(&mut s, &mut p, &mut w, 1.0, "step", |_, _, _| true);
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(w.guard.refused_for(Bad::Unsigned), 1, "{}", w.trust_words());
    assert_eq!(w.guard.refused_for(Bad::Forged), 1, "{}", w.trust_words());
    // The station saw the forged events too (its own come back to it) and the ack.
    assert_eq!(p.guard.refused_for(Bad::Unsigned), 2, "{}", p.status());
    assert_eq!(p.guard.refused_for(Bad::Forged), 1, "{}", p.status());
    assert!(
        w.alerts().iter().all(|a| a.text() != "Mrs Kim: FORGED"),
        "a forged alert is never listed"
    );
    assert_eq!(w.alerts().len(), real_alerts);
    assert!(
        w.trust_words().contains("refused 2 messages"),
        "{}",
        w.trust_words()
    );
    assert!(
        p.status().contains("refused 3 messages ("),
        "{}",
        p.status()
    );
    assert_eq!(p.acknowledgements, 0);
    assert!(
        s.feed
            .live_station()
            .expect("live")
            .alerts
            .all()
            .all(|a| a.acked_s.is_none()),
        "no alert acknowledged by a forgery"
    );
    // The viewer's own, signed and by a caregiver the site lists, is taken.
    assert!(w.acknowledge(SITE, &open.alert["key"]), "{}", w.message);
    run_until(&mut s, &mut p, &mut w, 20.0, "acknowledged", |_, p, _| {
        p.acknowledgements == 1
    });
    // What the CLI viewer prints says what it refused.
    let v = watch_summary(&[
        &broker.url_text_as("nurse", "nurse-pw", &key),
        "--seconds",
        "1.5",
    ]);
    assert_eq!(v["trust"]["signed"], true, "{v}");
    assert_eq!(
        v["sites"][0]["wearers"].as_array().map(Vec::len),
        Some(4),
        "{v}"
    );
}

#[test]
fn ten_megabyte_retained_messages_on_every_subscribed_topic_are_dropped_and_counted() {
    let dir = fresh_dir("big");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let stranger = broker.client_as("stranger", 16, None);
    let big = vec![b'x'; 10 << 20];
    // Every topic the station (ack, events) and the viewer (status, states, events) take.
    let topics = [
        format!("pns/{SITE}/ack"),
        format!("pns/{SITE}/events"),
        format!("pns/{SITE}/wearers/99/state"),
        format!("pns/{SITE}/beacons/999/state"),
        "pns/elsewhere/status".to_owned(),
    ];
    for t in &topics {
        stranger
            .publish(t, QoS::AtLeastOnce, true, big.clone())
            .expect("sent");
    }
    // Retained at the broker before anyone connects.
    let until = Instant::now() + Duration::from_secs(20);
    while broker.log_lines("Received PUBLISH from stranger") < topics.len() {
        assert!(Instant::now() < until, "the broker never took them");
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut s = station(&dir, 3.5 * 3600.0);
    let mut p = publisher(broker.url(), &s, &dir);
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    run_until(
        &mut s,
        &mut p,
        &mut w,
        30.0,
        "working beside them",
        |_, p, w| {
            p.connected()
                && p.waiting() == 0
                && p.guard.oversized_total() >= 2
                && w.guard.oversized_total() >= 4
                && w.sites.get(SITE).is_some_and(|v| v.wearers.len() == 4)
        },
    );
    assert!(
        p.guard.oversized.contains_key(&topics[0]),
        "{:?}",
        p.guard.oversized
    );
    assert!(p.status().contains("dropped 2 over 1 MB"), "{}", p.status());
    assert_eq!(p.guard.oversized[&topics[0]], (1, 10 << 20));
    for t in &topics[1..] {
        assert!(
            w.guard.oversized.contains_key(t),
            "{t}: {:?}",
            w.guard.oversized
        );
    }
    // Still connected a while on: nothing cut either off.
    run_until(&mut s, &mut p, &mut w, 5.0, "still up", |_, p, w| {
        p.connected() && w.connected()
    });
    // The command-line viewer too.
    let v = watch_summary(&[
        &format!("mqtt://127.0.0.1:{}", broker.port),
        "--insecure-broker",
        "--seconds",
        "2",
    ]);
    assert!(
        v["trust"]["oversized"]
            .as_array()
            .is_some_and(|a| a.len() >= 3),
        "{}",
        v["trust"]
    );
}

#[test]
fn a_hundred_thousand_forged_events_and_acknowledgements_leave_what_is_held_capped() {
    let dir = fresh_dir("flood");
    let broker = Mosquitto::start(
        &dir,
        "allow_anonymous true",
        "max_queued_messages 200000\nmax_inflight_messages 0\n",
    );
    let mut s = station(&dir, 3.5 * 3600.0);
    let mut p = publisher(broker.url(), &s, &dir);
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    run_until(&mut s, &mut p, &mut w, 20.0, "connected", |_, p, w| {
        p.connected() && w.connected() && w.sites.contains_key(SITE)
    });
    let flood = broker.client_as("flood", 1000, None);
    let n = 100_000u64;
    let _flooding = std::thread::Builder::new()
        .name("flood".into())
        .spawn(move || {
            for i in 0..n {
                let ev = json!({"v":1,"site":SITE,"id":format!("{SITE}/raised/f{i}"),
                "event":"raised","alert":{"key":{"kind":"inactivity","subject":{"wearer":1},
                "raised_ms":i},"text":"forged","raised_unix_s":1.0}});
                let ack = json!({"v":1,"by":"Nurse Ada","key":{"kind":"inactivity",
                "subject":{"wearer":1},"raised_ms":i}});
                let _ = flood.publish(
                    format!("pns/{SITE}/events"),
                    QoS::AtMostOnce,
                    false,
                    ev.to_string(),
                );
                let _ = flood.publish(
                    format!("pns/{SITE}/ack"),
                    QoS::AtMostOnce,
                    false,
                    ack.to_string(),
                );
            }
        });
    let until = Instant::now() + Duration::from_mins(2);
    while w.messages < n / 2 {
        assert!(
            Instant::now() < until,
            "only {} messages arrived",
            w.messages
        );
        std::thread::sleep(Duration::from_millis(20));
        s.tick(0.02);
        p.tick(&mut s, 0.02);
        w.poll();
    }
    let (events, ids, alerts) = w.held();
    assert!(
        events <= pns_station::mqtt::watch::EVENTS_KEPT,
        "{events} events"
    );
    assert!(ids <= pns_station::limits::VIEWER_EVENT_IDS, "{ids} ids");
    assert!(
        alerts <= pns_station::limits::VIEWER_ALERTS_PER_SITE + 1,
        "{alerts} alerts"
    );
    let held = s.feed.live_station().expect("live").alerts.all().count();
    assert!(
        p.acknowledgers_held() <= held,
        "{} names held",
        p.acknowledgers_held()
    );
    assert!(
        p.guard.refused_total() > 1000,
        "the forged acknowledgements are counted: {}",
        p.status()
    );
    assert!(p.connected(), "{}", p.status());
    assert!(w.connected(), "{}", w.status());
}

/// A viewer of every site follows the site its user named past the sites cap, however many
/// sites the broker holds.
#[test]
fn the_site_a_user_named_is_followed_past_the_sites_cap() {
    let dir = fresh_dir("named");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "max_queued_messages 20000\n");
    let flood = broker.client_as("sites", 1000, None);
    let cap = pns_station::mqtt::watch::MAX_SITES;
    for i in 0..cap + 100 {
        let site = format!("fake-{i:05}");
        let v = json!({"v":1,"site":site,"online":true});
        flood
            .publish(
                format!("pns/{site}/status"),
                QoS::AtLeastOnce,
                true,
                v.to_string(),
            )
            .expect("sent");
    }
    let v = json!({"v":1,"site":"wing-b","online":true,"name":"Wing B"});
    flood
        .publish("pns/wing-b/status", QoS::AtLeastOnce, true, v.to_string())
        .expect("sent");
    let until = Instant::now() + Duration::from_secs(20);
    while broker.log_lines("Received PUBLISH from sites") < cap + 101 {
        assert!(Instant::now() < until, "the broker never took them");
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    w.named.push("wing-b".into());
    let until = Instant::now() + Duration::from_secs(20);
    while w.messages < (cap + 101) as u64 {
        assert!(Instant::now() < until, "{} messages", w.messages);
        std::thread::sleep(Duration::from_millis(20));
        w.poll();
    }
    assert_eq!(w.sites.get("wing-b").and_then(|v| v.name()), Some("Wing B"));
    assert!(w.sites_over_cap > 0);
    assert!(w.sites.len() <= cap + 1);
}
