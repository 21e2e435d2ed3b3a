//! The station core keeps watch with no window drawn: a simulated station node on a real
//! pseudo-terminal, fed fast, with the GUI's app built but never drawn (no `ui` call at all);
//! every byte reaches the log, every alert the journal and a real Mosquitto, and the node is
//! never kept from writing. Unplugging the receiver is an alert within seconds; a new port
//! continues the day; `serve` is the same core without a window; a viewer never publishes.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use pns_station::app::Feed;
use pns_station::model::alerts::AlertKind;
use pns_station::mqtt::watch::Watcher;
use pns_station::protocol::xbee::ApiMode;
use pns_station::record::journal::{self, JournalEvent};
use pns_station::sim::network::Simulation;
use pns_station::sim::pty::PtyNode;
use pns_station::station::PublishChoice;
use pns_station::ui::{App, Persisted};

use crate::mqtt::mosquitto::{Mosquitto, fresh_dir};
use crate::util::scenario;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// An app (never drawn) whose station's site is the alerts day, in `dir`.
fn app_in(dir: &Path) -> App {
    std::fs::create_dir_all(dir).expect("dir");
    std::fs::copy(
        root().join("assets/scenarios/alerts-day.ron"),
        dir.join("site.ron"),
    )
    .expect("site");
    App::new(
        Persisted::default(),
        Feed::None("test".into()),
        dir.join("wearers.ron"),
    )
}

/// The alerts day's node, fast-forwarded to `from_s` (what it said before is not sent).
fn node_from(from_s: f64) -> PtyNode {
    let mut sim = Simulation::new(scenario("alerts-day"));
    sim.run_until(from_s);
    let _ = sim.take_wire();
    PtyNode::open(sim).expect("pty")
}

fn connect(app: &App, path: &str) {
    let mut core = app.core.lock();
    let wake = core.waker().as_fn();
    let note = core
        .session
        .connect_serial(path, 115_200, ApiMode::Escaped, wake);
    assert!(note.is_none(), "{note:?}");
}

fn wait_for(what: &str, secs: f64, mut done: impl FnMut() -> bool) {
    let until = Instant::now() + Duration::from_secs_f64(secs);
    while !done() {
        assert!(Instant::now() < until, "{what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_watch_goes_on_for_ten_simulated_minutes_with_no_frame_drawn() {
    let dir = fresh_dir("core-undrawn");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let mut app = app_in(&dir.join("station"));
    // Mr Choi's battery goes under 3400 mV in these ten minutes (13:40 into the day).
    let (from_s, to_s) = (13_200.0, 13_800.0);
    let mut node = node_from(from_s);
    connect(&app, &node.path());
    app.core.lock().publishing.choose(Some(PublishChoice {
        url: format!("mqtt://127.0.0.1:{}", broker.port),
        serial: true,
        insecure: true,
        ..PublishChoice::default()
    }));
    let mut viewer = Watcher::start(&broker.url(), None, None).expect("viewer");
    app.start_core(|| {}).expect("core thread");
    // The link empties the port's input when it opens it (what waited there is an old
    // node's): the node speaks only once the port is open, or its first bytes are not counted.
    wait_for(
        "the link opened the port",
        30.0,
        || matches!(&app.core.lock().session.feed, Feed::Serial(s) if s.connected_at.is_some()),
    );
    // 30 simulated seconds a real second, as fast as a day at 30x.
    let started = Instant::now();
    let mut said = 0usize;
    while node.sim.time_s() < to_s {
        let t = (from_s + started.elapsed().as_secs_f64() * 30.0).min(to_s);
        said += node.step(t).expect("the node writes");
        assert_eq!(node.dropped, 0, "the station kept reading");
        viewer.poll();
        std::thread::sleep(Duration::from_millis(5));
    }
    // The last bytes through the link, the model and the log (a deadline, not a speed: the
    // other tests share the two cores meanwhile).
    wait_for("the core took every byte", 60.0, || {
        let _ = node.step(to_s);
        let core = app.core.lock();
        matches!(&core.session.feed, Feed::Serial(s) if s.bytes >= said as u64)
    });
    assert_eq!(node.waiting(), 0);
    let logs = dir.join("station/logs");
    wait_for("the log holds every byte", 10.0, || {
        crate::link::logged_bytes(&logs).len() >= said
    });
    assert_eq!(
        crate::link::logged_bytes(&logs).len(),
        said,
        "every byte in the log, once"
    );
    // Every alert raised is in the journal and reached the broker.
    let (keys, made): (Vec<_>, Vec<String>) = {
        let core = app.core.lock();
        let st = core.session.feed.live_station().expect("station");
        let keys: Vec<_> = st.alerts.all().map(|a| (a.key(), a.kind)).collect();
        let p = core.publishing.publisher.as_ref().expect("publishing");
        (keys, p.made().map(str::to_owned).collect())
    };
    assert!(
        keys.iter().any(|(_, k)| *k == AlertKind::LowBattery),
        "the low battery was seen: {keys:?}"
    );
    let entries = journal::read(&logs.join(journal::FILE_NAME));
    for (key, _) in &keys {
        assert!(
            entries
                .iter()
                .any(|e| e.key == *key && e.event == JournalEvent::Raised),
            "{key:?} journaled"
        );
    }
    wait_for("every event reached the broker", 20.0, || {
        viewer.poll();
        made.iter()
            .all(|id| viewer.events.iter().any(|e| e.id == *id))
    });
    assert!(!made.is_empty());
    assert!(app.core.lock().steps > 100, "the core stepped on its own");
}

#[test]
fn an_unplugged_receiver_is_an_alert_within_5_s_and_a_new_port_continues_the_day() {
    let dir = fresh_dir("core-unplug");
    let mut app = app_in(&dir.join("station"));
    let mut node = node_from(3600.0);
    connect(&app, &node.path());
    app.start_core(|| {}).expect("core thread");
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(3) {
        let _ = node.step(3600.0 + started.elapsed().as_secs_f64() * 20.0);
        std::thread::sleep(Duration::from_millis(5));
    }
    // What the day knows of each wearer: when first heard, and the steps so far.
    let day_of = |app: &App| -> Vec<(u16, Option<f64>, u64)> {
        let core = app.core.lock();
        core.session
            .feed
            .live_station()
            .map(|st| {
                st.wearers
                    .iter()
                    .map(|(id, w)| (*id, w.first_seen_s, w.total_steps()))
                    .collect()
            })
            .unwrap_or_default()
    };
    wait_for("wearers heard", 10.0, || {
        day_of(&app).iter().filter(|w| w.1.is_some()).count() >= 2
    });
    let before = day_of(&app);
    let lost = |app: &App| {
        let core = app.core.lock();
        core.session.feed.live_station().is_some_and(|st| {
            st.alerts
                .all()
                .any(|a| a.kind == AlertKind::ReceiverLost && a.cleared_s.is_none())
        })
    };
    // Unplugged: the node and its terminal are gone.
    let unplugged = Instant::now();
    drop(node);
    wait_for("an alert within 5 s", 5.0, || lost(&app));
    assert!(unplugged.elapsed() < Duration::from_secs(5));
    let raised = app.core.lock().take_raised();
    assert!(
        raised.iter().any(|r| r.contains("receiver unplugged")),
        "{raised:?}"
    );
    let logs = dir.join("station/logs");
    let journaled = |kind: &str, event: &str| {
        std::fs::read_to_string(logs.join(journal::FILE_NAME))
            .unwrap_or_default()
            .lines()
            .any(|l| l.contains(kind) && l.contains(event))
    };
    assert!(journaled("receiver_lost", "raised"));
    // Plugged into another socket: a new path, the same day.
    let mut node = node_from(3700.0);
    connect(&app, &node.path());
    let again = Instant::now();
    wait_for("back", 10.0, || {
        let _ = node.step(3700.0 + again.elapsed().as_secs_f64() * 20.0);
        !lost(&app)
    });
    assert!(journaled("receiver_lost", "cleared"));
    let after = day_of(&app);
    for (id, first, steps) in before.iter().filter(|w| w.1.is_some()) {
        let (_, first_now, steps_now) = after
            .iter()
            .find(|w| w.0 == *id)
            .copied()
            .expect("still there");
        assert_eq!(first_now, *first, "wearer {id}'s day goes on");
        assert!(
            steps_now >= *steps,
            "wearer {id}'s steps: {steps} then {steps_now}"
        );
    }
}

#[test]
fn serve_keeps_watch_without_a_window_and_says_its_status_as_json() {
    use std::io::BufRead as _;
    let dir = fresh_dir("serve");
    let mut node = node_from(3600.0);
    let _children = crate::util::children();
    let mut child = crate::util::station_command()
        .args(["serve", "--port", &node.path(), "--out"])
        .arg(dir.join("logs"))
        .arg("--site")
        .arg(root().join("assets/scenarios/alerts-day.ron"))
        .args(["--status-interval", "0.5", "--seconds", "6"])
        .env("XDG_CONFIG_HOME", dir.join("config"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("serve starts");
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(7) && child.try_wait().ok().flatten().is_none() {
        let _ = node.step(3600.0 + started.elapsed().as_secs_f64() * 10.0);
        assert_eq!(node.dropped, 0);
        std::thread::sleep(Duration::from_millis(5));
    }
    let out = child.wait_with_output().expect("serve ends");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("connected to /dev"), "{err}");
    let last: serde_json::Value = out
        .stdout
        .lines()
        .map_while(Result::ok)
        .last()
        .and_then(|l| serde_json::from_str(&l).ok())
        .expect("a JSON status line");
    assert_eq!(last["link"]["connected"], true, "{last}");
    assert!(last["link"]["events"].as_u64().unwrap_or(0) > 0, "{last}");
    assert_eq!(last["site"], "alerts-day", "{last}");
    assert_eq!(last["wearers"], 4, "{last}");
}

#[test]
fn a_viewer_and_the_demo_publish_nothing_unless_asked() {
    let dir = fresh_dir("viewer");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    // A window that saved "Publish this station", showing the demo: the demo is not a
    // station, and is not published.
    let persisted = Persisted {
        broker_url: format!("mqtt://127.0.0.1:{}", broker.port),
        insecure_broker: true,
        publish: true,
        ..Persisted::default()
    };
    let app = App::new(
        persisted,
        pns_station::app::Session::demo_feed(pns_station::app::DEMO_START_S),
        dir.join("a/wearers.ron"),
    );
    let mut h = crate::gui::driven(app);
    let mut viewer = Watcher::start(&broker.url(), None, None).expect("viewer");
    let until = Instant::now() + Duration::from_secs(3);
    while Instant::now() < until {
        h.run_steps(1);
        viewer.poll();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(h.state().core.lock().publishing.publisher.is_none());
    assert!(viewer.connected(), "{}", viewer.status());
    assert!(viewer.sites.is_empty(), "{:?}", viewer.sites.keys());
}

#[test]
fn the_settings_saved_for_a_wearer_apply_when_it_is_first_heard_over_a_live_link() {
    use egui_kittest::kittest::Queryable as _;
    let dir = fresh_dir("first-heard");
    // Saved earlier, for a wearer this station has not heard yet (no site file names it).
    let mut saved = pns_station::config::WearerSettings::load(dir.join("wearers.ron"));
    let mut c = pns_station::model::WearerConfig::unconfigured(2);
    c.name = "Mr Resident".into();
    c.stride_m = 0.75;
    saved.set(c).expect("saved");
    let app = App::new(
        Persisted::default(),
        Feed::None("test".into()),
        dir.join("wearers.ron"),
    );
    let mut h = crate::gui::driven(app);
    h.set_size(egui::vec2(1400.0, 900.0));
    let mut node = node_from(3600.0);
    connect(h.state(), &node.path());
    let started = Instant::now();
    let heard = |h: &egui_kittest::Harness<'static, App>| {
        let s = h.state().session();
        s.feed
            .live_station()
            .and_then(|st| st.wearers.get(&2))
            .is_some_and(|w| w.last_seen_s.is_some())
    };
    while !heard(&h) {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "wearer 2 never heard"
        );
        let _ = node.step(3600.0 + started.elapsed().as_secs_f64() * 10.0);
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    h.run_steps(2);
    {
        let s = h.state().session();
        let w = &s.feed.live_station().expect("station").wearers[&2];
        assert_eq!(w.config.name, "Mr Resident");
        assert!(
            (w.config.stride_m - 0.75).abs() < 1e-9,
            "{}",
            w.config.stride_m
        );
    }
    assert!(
        h.query_by_label("Mr Resident").is_some(),
        "the card names him"
    );
    assert!(h.query_by_label_contains("Wearer 2").is_none());
}

#[test]
fn the_demos_permission_never_publishes_a_real_station() {
    let dir = fresh_dir("demo-permission");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    // Publish the demo ticked, Publish this station not: then a port is connected.
    let persisted = Persisted {
        broker_url: format!("mqtt://127.0.0.1:{}", broker.port),
        insecure_broker: true,
        publish_demo: true,
        ..Persisted::default()
    };
    let app = App::new(
        persisted,
        pns_station::app::Session::demo_feed(pns_station::app::DEMO_START_S),
        dir.join("a/wearers.ron"),
    );
    let mut h = crate::gui::driven(app);
    h.run_steps(2);
    let mut node = node_from(3600.0);
    connect(h.state(), &node.path());
    let mut viewer = Watcher::start(&broker.url(), None, None).expect("viewer");
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(4) {
        let _ = node.step(3600.0 + started.elapsed().as_secs_f64() * 10.0);
        // The core steps on its own between frames, with the choice the last frame made.
        h.state().core.lock().step(0.02);
        assert!(h.state().core.lock().publishing.publisher.is_none());
        if started.elapsed() > Duration::from_secs(2) {
            h.run_steps(1);
        }
        viewer.poll();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(matches!(h.state().session().feed, Feed::Serial(_)));
    assert!(h.state().core.lock().publishing.publisher.is_none());
    assert!(viewer.connected(), "{}", viewer.status());
    // The demo, published while it was shown, and nothing else.
    assert!(
        viewer.sites.keys().all(|k| k.starts_with("demo-")),
        "{:?}",
        viewer.sites.keys()
    );
}

/// The broker view belongs to the core: with no frame drawn, it still takes in what the
/// stations under the broker publish (their alerts reach the desktop as the station's own).
#[test]
fn the_broker_view_takes_in_the_stations_news_with_no_frame_drawn() {
    use pns_station::app::{Demo, Session};
    use pns_station::mqtt::publish::{Options, Publisher};
    let dir = fresh_dir("view-undrawn");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    // A station with alerts, publishing.
    let mut s = Session::new(Feed::None("start".into()), dir.join("b/wearers.ron"));
    s.set_feed(
        Feed::Demo(Box::new(Demo::new(scenario("alerts-day"), 3.5 * 3600.0))),
        Some(dir.join("b/logs")),
    );
    let mut p = Publisher::start(
        Options {
            url: broker.url(),
            raw: false,
            home_assistant: false,
            outbox: None,
        },
        &s,
    )
    .expect("publisher");
    // A window's core on its broker view, never drawn.
    let app = app_in(&dir.join("v"));
    app.core.lock().viewing = Some(Watcher::start(&broker.url(), None, None).expect("viewer"));
    wait_for("the view to hold the station's alerts", 30.0, || {
        s.tick(0.02);
        s.watch_alerts();
        p.tick(&mut s, 0.02);
        let mut core = app.core.lock();
        core.step(0.02);
        core.viewing
            .as_ref()
            .is_some_and(|w| !w.sites.is_empty() && !w.alerts().is_empty())
    });
}
