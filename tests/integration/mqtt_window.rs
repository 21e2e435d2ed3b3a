//! Stations and viewers through a real Mosquitto broker, continued: the window publishing and
//! watching, `serve` and a broker down at its start, a cut network, Home Assistant discovery,
//! what a viewer believes, a broker that will not take the events, acknowledgements of alerts
//! the station does not hold.

use crate::mqtt::mosquitto::{self, Mosquitto, fresh_dir};
use crate::mqtt::{alert_ids, publisher, run_until, station};
use crate::util::scenario;
use pns_station::app::{Feed, Session};
use pns_station::mqtt::BrokerUrl;
use pns_station::mqtt::publish::{Options, Publisher};
use pns_station::mqtt::watch::Watcher;
use std::io::{BufRead as _, Write as _};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Ticks *Insecure broker* (the test's broker has no login), and the window says so in red.
fn insecure(h: &mut egui_kittest::Harness<'static, pns_station::ui::App>) {
    use egui_kittest::kittest::Queryable as _;
    h.get_by_label("Broker options").click();
    h.run_steps(2);
    h.get_by_label("Insecure broker").click();
    h.run_steps(1);
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("INSECURE broker").is_some(),
        "the window says the broker is insecure"
    );
}

#[test]
fn the_window_publishes_its_station_and_watches_every_station_under_the_broker() {
    use egui_kittest::kittest::Queryable as _;
    let dir = fresh_dir("gui");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let url = format!("mqtt://127.0.0.1:{}", broker.port);
    // A window on the demo publishes it, as set in the Broker row.
    let mut a = crate::gui::harness_in(&dir.join("a"));
    a.get_by_label("Demo").click();
    a.run_steps(2);
    a.get_by_label("Broker").click();
    a.run_steps(1);
    a.get_by_label("Broker").type_text(&url);
    a.run_steps(1);
    insecure(&mut a);
    // The demo is published only by its own box, and as the demo.
    assert!(a.query_by_label("Publish this station").is_none());
    a.get_by_label("Publish the demo").click();
    let until = Instant::now() + Duration::from_secs(20);
    while !a
        .state()
        .core
        .lock()
        .publishing
        .publisher
        .as_ref()
        .is_some_and(Publisher::connected)
    {
        assert!(Instant::now() < until, "the window never published");
        a.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    // A station with alerts, without a window.
    let mut s = station(&dir.join("b"), 3.5 * 3600.0);
    let mut p = publisher(broker.url(), &s, &dir.join("b"));
    // The viewer: another window, on its broker view.
    let mut v = crate::gui::harness_in(&dir.join("v"));
    v.get_by_label("Broker").click();
    v.run_steps(1);
    v.get_by_label("Broker").type_text(&url);
    v.run_steps(1);
    insecure(&mut v);
    v.get_by_label("Watch broker").click();
    let step = |a: &mut egui_kittest::Harness<'static, pns_station::ui::App>,
                v: &mut egui_kittest::Harness<'static, pns_station::ui::App>,
                s: &mut Session,
                p: &mut Publisher| {
        a.run_steps(1);
        v.run_steps(1);
        s.tick(0.02);
        s.watch_alerts();
        p.tick(s, 0.02);
        std::thread::sleep(Duration::from_millis(10));
    };
    let until = Instant::now() + Duration::from_secs(30);
    loop {
        step(&mut a, &mut v, &mut s, &mut p);
        // Each under its name, beside a topic that says it is a simulation.
        let both = v
            .query_by_label("care-home-day (demo-care-home-day)")
            .is_some()
            && v.query_by_label("alerts-day (demo-alerts-day)").is_some()
            && v.query_all_by_label("Mrs Kim").count() == 2
            && v.query_all_by_label("Acknowledge").next().is_some();
        if both {
            break;
        }
        assert!(
            Instant::now() < until,
            "the broker view never showed both sites"
        );
    }
    assert!(
        v.query_all_by_label_contains("stale since")
            .next()
            .is_none()
            && v.query_all_by_label_contains("offline").next().is_none(),
        "both sites live"
    );
    // Acknowledged in the viewer: the station has it, and says so back.
    let open_before = s
        .feed
        .live_station()
        .map_or(0, |st| st.alerts.unacknowledged().count());
    // As a caregiver the site lists (its caregivers).
    v.get_by_label("Acknowledging as").click();
    v.run_steps(1);
    v.get_by_label("Acknowledging as").type_text("Nurse Ada");
    v.run_steps(1);
    v.get_all_by_label("Acknowledge")
        .next()
        .expect("an alert to acknowledge")
        .click();
    let until = Instant::now() + Duration::from_secs(20);
    while p.acknowledgements == 0 || v.query_all_by_label("acknowledged").next().is_none() {
        assert!(
            Instant::now() < until,
            "the acknowledgement never came back"
        );
        step(&mut a, &mut v, &mut s, &mut p);
    }
    let open_after = s
        .feed
        .live_station()
        .map_or(0, |st| st.alerts.unacknowledged().count());
    assert_eq!(open_after + 1, open_before);
    // The stations go away, saying so: their sites are offline in the viewer, since when
    // they were last heard.
    drop(p);
    drop(a);
    let until = Instant::now() + Duration::from_secs(30);
    while v.query_all_by_label_contains("offline since").count() < 2 {
        assert!(Instant::now() < until, "both sites never showed offline");
        v.run_steps(1);
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn record_publishes_a_serial_station_and_waits_for_a_broker_down_at_its_start() {
    use pns_station::sim::network::Simulation;
    let dir = fresh_dir("record");
    let mut broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    // Down at the station's start.
    broker.stop();
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty");
    let path = serialport::SerialPort::name(&slave).expect("name");
    let logs = dir.join("logs");
    let _children = crate::util::children();
    let mut child = crate::util::station_command()
        .args(["record", "--port", &path, "--out"])
        .arg(&logs)
        .args(["--seconds", "40", "--insecure-broker", "--mqtt"])
        .arg(format!("mqtt://127.0.0.1:{}", broker.port))
        .arg("--site")
        .arg(crate::gui::root().join("assets/scenarios/square-walk.ron"))
        .env("XDG_CONFIG_HOME", dir.join("config"))
        .stderr(Stdio::piped())
        .spawn()
        .expect("record starts");
    // What it says, line by line (it says when the port is open).
    let (tx, said) = crossbeam_channel::bounded(1024);
    let err = child.stderr.take().expect("stderr");
    std::thread::Builder::new()
        .name("record's stderr".into())
        .spawn(move || {
            for l in std::io::BufReader::new(err).lines().map_while(Result::ok) {
                let _ = tx.send(l);
            }
        })
        .expect("thread");
    let mut lines = Vec::new();
    while !lines
        .iter()
        .any(|l: &String| l.contains("connected to /dev"))
    {
        let l = said
            .recv_timeout(Duration::from_secs(10))
            .unwrap_or_else(|_| panic!("the port never opened: {lines:#?}"));
        lines.push(l);
    }
    let logged = || {
        std::fs::read_dir(&logs).map_or(0, |d| {
            d.flatten()
                .filter(|e| e.file_name().to_string_lossy().contains(".pnslog"))
                .count()
        })
    };
    let mut sim = Simulation::new(scenario("square-walk"));
    sim.run_until(60.0);
    master.write_all(&sim.take_wire()).expect("write");
    // The broker comes up: the station, which kept recording, publishes what it has.
    std::thread::sleep(Duration::from_millis(500));
    broker.run();
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    let until = Instant::now() + Duration::from_secs(30);
    let steps = |w: &Watcher| {
        w.sites
            .get("square-walk")
            .and_then(|v| v.wearers.values().next())
            .and_then(|x| x["steps"].as_u64())
            .unwrap_or(0)
    };
    while steps(&w) == 0 {
        assert!(
            Instant::now() < until,
            "the station never published: {}",
            w.status()
        );
        std::thread::sleep(Duration::from_millis(50));
        w.poll();
    }
    assert!(w.sites["square-walk"].online());
    lines.extend(said.try_iter());
    assert!(
        lines.iter().any(|l| l.contains("cannot reach the broker")),
        "it said the broker was away: {lines:#?}"
    );
    let _ = child.kill();
    let _ = child.wait();
    drop(slave);
    // What it recorded meanwhile is in its log, broker or not.
    assert!(logged() >= 1);
}

/// A network cable between a client and the broker: a TCP relay that can be cut (bytes are
/// dropped both ways and the connections stay open, as when a cable is pulled or a switch
/// dies: no reset reaches either end) and mended (new connections pass again; those of
/// before the cut stay dead).
struct Cable {
    port: u16,
    cut: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

impl Cable {
    /// Odd: cut. Each cut or mend moves it on; a connection passes bytes only while it is
    /// even and the same as when the connection was made.
    fn new(broker_port: u16) -> Self {
        use std::sync::atomic::Ordering;
        let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        let port = listener.local_addr().expect("addr").port();
        let cut = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let state = cut.clone();
        std::thread::Builder::new()
            .name("cable".into())
            .spawn(move || {
                for client in listener.incoming().flatten() {
                    let Ok(server) = std::net::TcpStream::connect(("127.0.0.1", broker_port))
                    else {
                        continue;
                    };
                    let born = state.load(Ordering::SeqCst);
                    for (from, to) in [
                        (client.try_clone(), server.try_clone()),
                        (server.try_clone(), client.try_clone()),
                    ] {
                        let (Ok(mut from), Ok(mut to)) = (from, to) else {
                            continue;
                        };
                        let state = state.clone();
                        let _ =
                            std::thread::Builder::new()
                                .name("cable end".into())
                                .spawn(move || {
                                    let mut buf = [0_u8; 16384];
                                    while let Ok(n) = std::io::Read::read(&mut from, &mut buf) {
                                        if n == 0 {
                                            break;
                                        }
                                        let now = state.load(Ordering::SeqCst);
                                        if now == born
                                            && now.is_multiple_of(2)
                                            && to.write_all(&buf[..n]).is_err()
                                        {
                                            break;
                                        }
                                    }
                                });
                    }
                }
            })
            .expect("thread");
        Self { port, cut }
    }

    fn cut(&self) {
        self.cut.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    }

    fn mend(&self) {
        self.cut.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    }
}

#[test]
fn a_cut_network_is_noticed_and_what_happened_meanwhile_arrives_once_after() {
    let dir = fresh_dir("cut");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let cable = Cable::new(broker.port);
    let mut s = station(&dir, 13_000.0);
    let mut through_cable =
        BrokerUrl::parse(&format!("mqtt://127.0.0.1:{}", cable.port)).expect("url");
    through_cable.insecure = true;
    let mut p = publisher(through_cable, &s, &dir);
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    run_until(&mut s, &mut p, &mut w, 20.0, "first events", |_, p, w| {
        p.connected() && p.waiting() == 0 && !w.events.is_empty()
    });
    cable.cut();
    // Nothing says the connection is gone: the station finds out by its keep-alive.
    if let Feed::Demo(d) = &mut s.feed {
        d.speed = 100.0;
    }
    run_until(
        &mut s,
        &mut p,
        &mut w,
        30.0,
        "the cut noticed",
        |s, p, _| {
            !p.connected()
                && s.feed
                    .live_station()
                    .is_some_and(|st| st.now_s > 1_772_438_400.0 + 13_600.0)
        },
    );
    assert!(p.waiting() >= 1, "the low battery waits: {}", p.status());
    assert!(
        !w.events.iter().any(|e| e.id.contains("low_battery")),
        "nothing passed the cut"
    );
    cable.mend();
    run_until(
        &mut s,
        &mut p,
        &mut w,
        40.0,
        "delivered after",
        |_, p, w| {
            p.connected()
                && p.waiting() == 0
                && w.events.iter().any(|e| e.id.contains("low_battery"))
        },
    );
    let ids = alert_ids(&w);
    for id in p.made() {
        assert!(
            ids.iter().any(|i| i == id),
            "{id} lost at the cut: {ids:#?}"
        );
    }
}

#[test]
fn home_assistant_discovery_names_each_wearers_sensors_on_its_state_topic() {
    let dir = fresh_dir("ha");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let mut s = station(&dir, 3600.0);
    let mut p = Publisher::start(
        Options {
            url: broker.url(),
            raw: false,
            outbox: None,
            home_assistant: true,
        },
        &s,
    )
    .expect("publisher");
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    run_until(&mut s, &mut p, &mut w, 20.0, "state", |_, _, w| {
        w.sites
            .get("demo-alerts-day")
            .is_some_and(|v| v.wearers.len() == 4)
    });
    // What Home Assistant reads: a plain client on homeassistant/#, late (retained).
    let mut opts = rumqttc::MqttOptions::new("ha-test", "127.0.0.1", broker.port);
    opts.set_keep_alive(Duration::from_secs(5));
    let (client, mut conn) = rumqttc::Client::new(opts, 16);
    client
        .subscribe("homeassistant/#", rumqttc::QoS::AtLeastOnce)
        .expect("subscribe");
    let mut configs = std::collections::BTreeMap::new();
    let until = Instant::now() + Duration::from_secs(10);
    while configs.len() < 16 && Instant::now() < until {
        if let Ok(Ok(rumqttc::Event::Incoming(rumqttc::Packet::Publish(m)))) =
            conn.recv_timeout(Duration::from_millis(200))
        {
            assert!(m.retain, "discovery is retained");
            let v: serde_json::Value = serde_json::from_slice(&m.payload).expect("json");
            configs.insert(m.topic, v);
        }
    }
    assert_eq!(
        configs.len(),
        16,
        "four sensors a wearer: {:#?}",
        configs.keys()
    );
    let kim = &configs["homeassistant/sensor/pns_demo_alerts_day_1/battery/config"];
    assert_eq!(kim["state_topic"], "pns/demo-alerts-day/wearers/1/state");
    assert_eq!(kim["device"]["name"], "Mrs Kim");
    assert_eq!(kim["unit_of_measurement"], "V");
    assert_eq!(kim["availability_topic"], "pns/demo-alerts-day/status");
    // The templates read fields the state has.
    let state = &w.sites["demo-alerts-day"].wearers[&1];
    for field in ["battery_mv", "room", "level", "steps"] {
        assert!(state.get(field).is_some(), "{field} in {state}");
        assert!(
            configs.values().any(|c| c["value_template"]
                .as_str()
                .is_some_and(|t| t.contains(field))),
            "a template reads {field}"
        );
    }
    assert!(state["battery_mv"].as_f64().is_some());
}

#[test]
fn a_viewer_believes_what_a_sites_states_say_now_and_nothing_from_another_site() {
    let dir = fresh_dir("believe");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    // A station played by hand: a plain client.
    let client = broker.publishing_client("hand", 64);
    let put = |topic: &str, v: &serde_json::Value| {
        client
            .publish(topic, rumqttc::QoS::AtLeastOnce, true, v.to_string())
            .expect("publish");
    };
    let alert = serde_json::json!({
        "key": {"kind": "inactivity", "subject": {"wearer": 1}, "raised_ms": 1},
        "kind": "inactivity", "urgent": true, "text": "A: inactive", "raised_unix_s": 1.0,
        "cleared_unix_s": null, "acknowledged_unix_s": null,
    });
    put(
        "pns/x/wearers/1/state",
        &serde_json::json!({"v": 1, "site": "x", "id": 1, "name": "A", "alerts": [alert]}),
    );
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    let until = Instant::now() + Duration::from_secs(10);
    let open = |w: &Watcher| w.alerts().iter().filter(|a| a.open).count();
    while open(&w) == 0 {
        assert!(Instant::now() < until, "the alert never came");
        w.poll();
        std::thread::sleep(Duration::from_millis(20));
    }
    // Open while the state lists it, past the moment an alert just arrived is open anyway.
    let until = Instant::now() + Duration::from_secs(4);
    while Instant::now() < until {
        w.poll();
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(open(&w), 1, "listed, so open");
    // Closed at the station, and the viewer missed the events: the state no longer lists it.
    put(
        "pns/x/wearers/1/state",
        &serde_json::json!({"v": 1, "site": "x", "id": 1, "name": "A", "alerts": []}),
    );
    // Another site's payload under this site's topic is not believed.
    put(
        "pns/x/wearers/2/state",
        &serde_json::json!({"v": 1, "site": "y", "id": 2, "name": "B", "alerts": []}),
    );
    let until = Instant::now() + Duration::from_secs(10);
    while open(&w) > 0 || w.refused == 0 {
        assert!(Instant::now() < until, "still open: {:?}", w.alerts());
        w.poll();
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(w.alerts().len(), 1, "kept, as closed");
    assert!(!w.sites["x"].wearers.contains_key(&2));
    // A wearer the station cleared (an empty retained message) leaves the view.
    client
        .publish(
            "pns/x/wearers/1/state",
            rumqttc::QoS::AtLeastOnce,
            true,
            Vec::new(),
        )
        .expect("publish");
    let until = Instant::now() + Duration::from_secs(10);
    while w.sites["x"].wearers.contains_key(&1) {
        assert!(Instant::now() < until, "the wearer stayed");
        w.poll();
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_broker_that_will_not_take_the_events_is_said_and_the_events_wait() {
    let dir = fresh_dir("acl");
    let passwords = mosquitto::password_file(&dir, "wing", "pw");
    // This station may read its events but not write them: Mosquitto drops them silently.
    std::fs::write(
        dir.join("acl"),
        "user wing\ntopic read pns/demo-alerts-day/events\ntopic readwrite pns/demo-alerts-day/status\n\
         topic readwrite pns/demo-alerts-day/wearers/#\ntopic readwrite pns/demo-alerts-day/beacons/#\n",
    )
    .expect("acl");
    let broker = Mosquitto::start(
        &dir,
        &format!(
            "allow_anonymous false\npassword_file {}\nacl_file {}",
            passwords.display(),
            dir.join("acl").display()
        ),
        "",
    );
    let url = broker.url_as("wing", "pw", "");
    let mut s = station(&dir, 3.5 * 3600.0);
    let mut p = publisher(url.clone(), &s, &dir);
    let mut w = Watcher::start(&url, None, None).expect("viewer");
    let wait = pns_station::mqtt::publish::UNTAKEN_WARN_S + 20.0;
    run_until(
        &mut s,
        &mut p,
        &mut w,
        wait,
        "the refusal said",
        |_, p, _| p.status().contains("ACL"),
    );
    assert!(p.connected());
    assert!(p.waiting() >= 1, "the events still wait: {}", p.status());
    assert!(w.events.is_empty(), "none got through");
}

#[test]
fn acknowledgements_of_alerts_the_station_does_not_hold_change_nothing() {
    let dir = fresh_dir("stranger-acks");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let mut s = station(&dir, 3.5 * 3600.0);
    let mut p = publisher(broker.url(), &s, &dir);
    let until = Instant::now() + Duration::from_secs(10);
    while !p.connected() {
        assert!(Instant::now() < until, "{}", p.status());
        s.tick(0.02);
        p.tick(&mut s, 0.02);
        std::thread::sleep(Duration::from_millis(20));
    }
    let open = |s: &Session| {
        s.feed
            .live_station()
            .map_or(0, |st| st.alerts.unacknowledged().count())
    };
    let before = open(&s);
    assert!(before > 0, "the station has alerts to acknowledge");
    // A stranger on the broker: many acknowledgements of alerts that never were.
    let client = broker.publishing_client("stranger", 1024);
    for i in 0..500 {
        let ack = serde_json::json!({
            "key": {"kind": "inactivity", "subject": {"wearer": 1}, "raised_ms": i},
            "by": "x".repeat(1000),
        });
        client
            .publish(
                format!("pns/{}/ack", p.site),
                rumqttc::QoS::AtLeastOnce,
                false,
                ack.to_string(),
            )
            .expect("publish");
    }
    let until = Instant::now() + Duration::from_secs(4);
    while Instant::now() < until {
        s.tick(0.02);
        p.tick(&mut s, 0.02);
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(p.acknowledgements, 0, "none applied");
    assert_eq!(open(&s), before, "nothing acknowledged");
}
