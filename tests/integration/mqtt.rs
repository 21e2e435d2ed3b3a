//! Stations and viewers through a real Mosquitto broker (Debian's `mosquitto`), started by
//! each test on a free loopback port with a config file the test writes: retained state a
//! late viewer sees at once, alerts seen once, acknowledgements back to the station and its
//! journal, a broker restarted mid-stream, a wrong password, TLS.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use pns_station::app::{Demo, Feed, Session};
use pns_station::mqtt::BrokerUrl;
use pns_station::mqtt::publish::{Options, Publisher};
use pns_station::mqtt::watch::Watcher;

use crate::util::scenario;

#[path = "../support/mosquitto.rs"]
pub(crate) mod mosquitto;
use mosquitto::{Mosquitto, fresh_dir};

/// A station on the alerts day from `from_s` into it, its files in `dir`.
pub(crate) fn station(dir: &Path, from_s: f64) -> Session {
    let sc = scenario("alerts-day");
    let mut s = Session::new(Feed::None("start".into()), dir.join("wearers.ron"));
    s.set_feed(
        Feed::Demo(Box::new(Demo::new(sc, from_s))),
        Some(dir.join("logs")),
    );
    s
}

pub(crate) fn publisher(url: BrokerUrl, session: &Session, dir: &Path) -> Publisher {
    Publisher::start(
        Options {
            url,
            raw: false,
            home_assistant: false,
            outbox: Some(dir.join("logs").join(pns_station::mqtt::outbox::FILE_NAME)),
        },
        session,
    )
    .expect("publisher")
}

/// Runs station and viewer together until `done` (or fails after `secs`).
pub(crate) fn run_until(
    s: &mut Session,
    p: &mut Publisher,
    w: &mut Watcher,
    secs: f64,
    what: &str,
    mut done: impl FnMut(&Session, &Publisher, &Watcher) -> bool,
) {
    let until = Instant::now() + Duration::from_secs_f64(secs);
    while !done(s, p, w) {
        assert!(
            Instant::now() < until,
            "{what}: not within {secs} s; station: {}; viewer: {}",
            p.status(),
            w.status()
        );
        std::thread::sleep(Duration::from_millis(20));
        s.tick(0.02);
        s.watch_alerts();
        p.tick(s, 0.02);
        w.poll();
    }
}

/// `pns-station watch ARGS --summary`: it succeeds, and what it printed.
pub(crate) fn watch_summary(args: &[&str]) -> serde_json::Value {
    let out = crate::util::station_command()
        .arg("watch")
        .args(args)
        .arg("--summary")
        .output()
        .expect("watch");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("json")
}

pub(crate) fn alert_ids(w: &Watcher) -> Vec<String> {
    w.events.iter().map(|e| e.id.clone()).collect()
}

#[test]
fn a_late_viewer_sees_every_wearer_at_once_and_each_alert_once() {
    let dir = fresh_dir("late");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    // Three and a half hours in: Mrs Kim's inactivity, Mr Park's unit off, Mrs Lee silent.
    let mut s = station(&dir, 3.5 * 3600.0);
    let raised = s.feed.live_station().expect("live").alerts.all().count();
    assert!(raised >= 2, "the day has alerts by then: {raised}");
    let mut p = publisher(broker.url(), &s, &dir);
    let mut early = Watcher::start(&broker.url(), None, None).expect("viewer");
    run_until(
        &mut s,
        &mut p,
        &mut early,
        20.0,
        "events delivered",
        |_, p, w| p.connected() && p.waiting() == 0 && w.events.len() >= raised,
    );
    assert_eq!(p.site, "demo-alerts-day");
    // A viewer that starts now has the state at once, from the broker's retained store.
    let mut late = Watcher::start(&broker.url(), None, None).expect("late viewer");
    let until = Instant::now() + Duration::from_secs(10);
    while late
        .sites
        .get("demo-alerts-day")
        .is_none_or(|v| v.wearers.len() < 4)
    {
        assert!(Instant::now() < until, "late viewer: {}", late.status());
        std::thread::sleep(Duration::from_millis(20));
        late.poll();
    }
    let site = &late.sites["demo-alerts-day"];
    assert!(site.online());
    // The topic says it is the demo; the name is the scenario's own.
    assert_eq!(site.name(), Some("alerts-day"));
    assert_eq!(site.beacons.len(), 5);
    let kim = &site.wearers[&1];
    assert_eq!(kim["name"], "Mrs Kim");
    assert!(kim["steps"].as_u64().is_some_and(|n| n > 0), "{kim}");
    // The ongoing alerts are in the retained states: the late viewer lists them too.
    assert!(late.alerts().len() >= raised.min(2), "{:?}", late.alerts());
    // Every event the station made is in the early viewer's list.
    let ids = alert_ids(&early);
    for id in p.made() {
        assert!(ids.iter().any(|i| i == id), "{id} missing: {ids:#?}");
    }

    // The command line prints the same.
    let v = watch_summary(&[
        &format!("mqtt://127.0.0.1:{}", broker.port),
        "--insecure-broker",
        "--seconds",
        "1.5",
    ]);
    let sites = v["sites"].as_array().expect("sites");
    assert_eq!(sites.len(), 1, "{v}");
    assert_eq!(sites[0]["site"], "demo-alerts-day");
    assert_eq!(sites[0]["wearers"].as_array().map(Vec::len), Some(4), "{v}");
    assert_eq!(sites[0]["wearers"][0]["name"], "Mrs Kim");
    let out = crate::util::station_command()
        .args([
            "watch",
            &format!("mqtt://127.0.0.1:{}", broker.port),
            "--insecure-broker",
        ])
        .args(["--summary", "--seconds", "1", "--site", "demo-alerts-day"])
        .output()
        .expect("watch one site");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["wearers"].as_array().map(Vec::len), Some(4), "{v}");
}

#[test]
fn an_acknowledgement_in_the_viewer_reaches_the_station_and_its_journal() {
    let dir = fresh_dir("ack");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let mut s = station(&dir, 3.5 * 3600.0);
    let mut p = publisher(broker.url(), &s, &dir);
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    run_until(
        &mut s,
        &mut p,
        &mut w,
        20.0,
        "an alert in the viewer",
        |_, _, w| w.alerts().iter().any(|a| !a.acknowledged()),
    );
    let a = w
        .alerts()
        .into_iter()
        .find(|a| !a.acknowledged())
        .expect("unacknowledged")
        .clone();
    // A name the site does not list is refused, and counted.
    assert!(w.acknowledge(&a.site, &a.alert["key"]), "{}", w.message);
    run_until(&mut s, &mut p, &mut w, 20.0, "refused", |_, p, _| {
        p.guard.refused_total() == 1
    });
    assert_eq!(p.acknowledgements, 0);
    assert!(
        p.status().contains("no caregiver the site lists"),
        "{}",
        p.status()
    );
    "Nurse Ada".clone_into(&mut w.caregiver);
    assert!(w.acknowledge(&a.site, &a.alert["key"]), "{}", w.message);
    let key = a.alert["key"].clone();
    run_until(
        &mut s,
        &mut p,
        &mut w,
        20.0,
        "acknowledged at the station",
        |_, _, w| {
            w.alerts()
                .iter()
                .any(|x| x.alert["key"] == key && x.acknowledged())
        },
    );
    assert_eq!(p.acknowledgements, 1);
    let st = s.feed.live_station().expect("live");
    let acked: Vec<_> = st.alerts.all().filter(|x| x.acked_s.is_some()).collect();
    assert_eq!(acked.len(), 1, "{acked:#?}");
    assert_eq!(serde_json::to_value(acked[0].key()).expect("key"), key);
    // The station journaled it, as an acknowledgement made at its own screen.
    let journal = std::fs::read_to_string(dir.join("logs").join("alerts.jsonl")).expect("journal");
    assert_eq!(
        journal
            .lines()
            .filter(|l| l.contains("\"acknowledged\""))
            .count(),
        1,
        "{journal}"
    );
    // The acknowledged event says who, once.
    let acks: Vec<_> = w
        .events
        .iter()
        .filter(|e| e.payload["event"] == "acknowledged")
        .collect();
    assert_eq!(acks.len(), 1);
    assert_eq!(acks[0].payload["by"], "Nurse Ada");
}

#[test]
fn a_broker_restarted_mid_stream_loses_no_event_and_shows_each_once() {
    restarted_mid_stream(false);
}

#[test]
fn a_broker_killed_mid_stream_loses_no_event_and_shows_each_once() {
    restarted_mid_stream(true);
}

/// The broker stopped (SIGTERM: it saves its sessions), or killed (SIGKILL: it has saved
/// them, as `autosave_interval 1` has it do each second), mid-stream, and started again.
pub(crate) fn restarted_mid_stream(kill: bool) {
    let dir = fresh_dir(if kill { "killed" } else { "restart" });
    let mut broker = Mosquitto::start(&dir, "allow_anonymous true", "autosave_interval 1");
    // 13000 s in: Mr Choi's battery runs low at 13500 s and the East rooms beacon falls
    // silent at about 14580 s, both while the broker is away or just back.
    let mut s = station(&dir, 13_000.0);
    let mut p = publisher(broker.url(), &s, &dir);
    // A viewer whose session the broker keeps (it saves it when it stops).
    let mut w = Watcher::start(
        &broker.url(),
        None,
        Some(format!("pns-test-viewer-{}", std::process::id())),
    )
    .expect("viewer");
    run_until(&mut s, &mut p, &mut w, 20.0, "first events", |_, p, w| {
        p.connected() && p.waiting() == 0 && !w.events.is_empty()
    });
    let before = w.events.len();
    if kill {
        // Its sessions saved a second ago at most.
        std::thread::sleep(Duration::from_millis(1500));
        broker.kill();
    } else {
        broker.stop();
    }
    // The station goes on: 600 simulated seconds a second, while the broker is down.
    if let Feed::Demo(d) = &mut s.feed {
        d.speed = 600.0;
    }
    let until = Instant::now() + Duration::from_secs(30);
    while s
        .feed
        .live_station()
        .is_some_and(|st| st.now_s < 1_772_438_400.0 + 13_700.0)
    {
        assert!(Instant::now() < until, "the demo did not advance");
        s.tick(0.25);
        s.watch_alerts();
        p.tick(&mut s, 0.25);
        w.poll();
    }
    // (The station's link finds the broker gone on its own thread.)
    let until = Instant::now() + Duration::from_secs(20);
    while p.connected() {
        assert!(Instant::now() < until, "the broker's going never noticed");
        std::thread::sleep(Duration::from_millis(20));
        p.tick(&mut s, 0.02);
    }
    assert!(p.waiting() >= 1, "the low battery waits: {}", p.status());
    let outbox = dir.join("logs").join(pns_station::mqtt::outbox::FILE_NAME);
    let held = std::fs::read_to_string(&outbox).expect("outbox on disk");
    assert!(held.contains("low_battery"), "{held}");
    broker.run();
    run_until(
        &mut s,
        &mut p,
        &mut w,
        60.0,
        "the beacon's silence, after",
        |s, p, w| {
            s.feed
                .live_station()
                .is_some_and(|st| st.now_s > 1_772_438_400.0 + 14_700.0)
                && p.waiting() == 0
                && w.events.iter().any(|e| {
                    e.payload["alert"]["kind"] == "beacon_silent" && e.payload["event"] == "raised"
                })
        },
    );
    assert!(w.events.len() > before);
    // Every event the station made reached the viewer (that each is listed once however
    // often it comes is shown below, with events sent again).
    let ids = alert_ids(&w);
    let st = s.feed.live_station().expect("live");
    for a in st.alerts.all() {
        let (id, _) = pns_station::mqtt::payload::alert_event(
            st,
            "demo-alerts-day",
            a,
            pns_station::record::journal::JournalEvent::Raised,
        );
        assert!(ids.contains(&id), "{id} never reached the viewer: {ids:#?}");
    }
    assert!(ids.iter().any(|i| i.contains("low_battery")), "{ids:#?}");
    // Every event of every kind the station made (raised, cleared), not only the raised.
    for id in p.made() {
        assert!(ids.iter().any(|i| i == id), "{id} never reached the viewer");
    }
    assert!(
        std::fs::read_to_string(&outbox)
            .unwrap_or_default()
            .trim()
            .is_empty(),
        "the outbox emptied"
    );

    // A station stopped before it noted that the broker had its events sends them again
    // when it runs again (at least once): the viewer lists each still once.
    let again = dir.join("again.jsonl");
    let lines = w
        .events
        .iter()
        .map(|e| e.payload.to_string())
        .collect::<Vec<_>>()
        .join(
            "
",
        );
    std::fs::write(&again, lines).expect("outbox");
    let shown = w.events.len();
    let mut p2 = Publisher::start(
        Options {
            url: broker.url(),
            raw: false,
            home_assistant: false,
            outbox: Some(again),
        },
        &s,
    )
    .expect("publisher");
    run_until(&mut s, &mut p2, &mut w, 20.0, "sent again", |_, p2, w| {
        p2.connected() && p2.waiting() == 0 && w.duplicates >= shown as u64
    });
    assert_eq!(w.events.len(), shown, "each event still once");
}

#[test]
fn a_wrong_password_is_said_plainly_and_not_retried_in_a_storm() {
    let dir = fresh_dir("password");
    let passwords = mosquitto::password_file(&dir, "nurse", "night shift");
    let broker = Mosquitto::start(
        &dir,
        &format!(
            "allow_anonymous false\npassword_file {}",
            passwords.display()
        ),
        "",
    );
    let good = broker.url_as("nurse", "night shift", "");
    let mut s = station(&dir, 3600.0);
    let mut p = publisher(good, &s, &dir);
    let mut w = Watcher::start(&broker.url_as("nurse", "wrong", ""), None, None).expect("viewer");
    let attempts = || broker.log_lines("New connection from");
    run_until(
        &mut s,
        &mut p,
        &mut w,
        20.0,
        "the right password connects",
        |_, p, w| p.connected() && w.status().contains("refused"),
    );
    assert!(
        w.status().contains("user name and password"),
        "{}",
        w.status()
    );
    assert!(!w.connected());
    // Three seconds on: the refused viewer has not tried again (it waits 30 s).
    let before = attempts();
    let until = Instant::now() + Duration::from_secs(3);
    while Instant::now() < until {
        std::thread::sleep(Duration::from_millis(50));
        w.poll();
    }
    assert!(attempts() <= before + 1, "{} attempts", attempts() - before);
    // The command line says it in one line, exit 2.
    let out = crate::util::station_command()
        .args([
            "watch",
            &broker.url_text_as("nurse", "wrong", ""),
            "--summary",
            "--seconds",
            "1",
        ])
        .output()
        .expect("watch");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("refused the login"), "{err}");
    assert!(!err.contains("wrong"), "the password is not shown: {err}");
}

/// A CA and a server certificate for 127.0.0.1, made with openssl.
pub(crate) fn certificates(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let run = |args: &[&str]| {
        let ok = Command::new("openssl")
            .args(args)
            .current_dir(dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .expect("openssl");
        assert!(ok.success(), "openssl {args:?}");
    };
    run(&[
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-days",
        "2",
        "-subj",
        "/CN=pns test CA",
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
    ]);
    run(&[
        "req",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-subj",
        "/CN=127.0.0.1",
        "-keyout",
        "server.key",
        "-out",
        "server.csr",
    ]);
    std::fs::File::create(dir.join("san.ext"))
        .and_then(|mut f| f.write_all(b"subjectAltName=IP:127.0.0.1,DNS:localhost\n"))
        .expect("ext");
    run(&[
        "x509",
        "-req",
        "-in",
        "server.csr",
        "-CA",
        "ca.pem",
        "-CAkey",
        "ca.key",
        "-CAcreateserial",
        "-days",
        "2",
        "-extfile",
        "san.ext",
        "-out",
        "server.pem",
    ]);
    (
        dir.join("ca.pem"),
        dir.join("server.pem"),
        dir.join("server.key"),
    )
}

#[test]
fn tls_to_the_broker_with_the_sites_own_ca() {
    let dir = fresh_dir("tls");
    let (ca, cert, key) = certificates(&dir);
    let broker = Mosquitto::start(
        &dir,
        &format!(
            "allow_anonymous true\ncafile {}\ncertfile {}\nkeyfile {}",
            ca.display(),
            cert.display(),
            key.display()
        ),
        "",
    );
    let mut url = BrokerUrl::parse(&format!(
        "mqtts://127.0.0.1:{}?ca={}",
        broker.port,
        ca.display()
    ))
    .expect("url");
    // (No login: the test says it may be used so.)
    url.insecure = true;
    let mut s = station(&dir, 3600.0);
    let mut p = publisher(url.clone(), &s, &dir);
    let mut w = Watcher::start(&url, None, None).expect("viewer");
    run_until(&mut s, &mut p, &mut w, 20.0, "state over TLS", |_, _, w| {
        w.sites
            .get("demo-alerts-day")
            .is_some_and(|v| v.wearers.len() == 4)
    });
    // Without the site's CA the broker is not believed: said, not connected.
    let mut no_ca = BrokerUrl::parse(&format!("mqtts://127.0.0.1:{}", broker.port)).expect("url");
    no_ca.insecure = true;
    let stranger = Watcher::start(&no_ca, None, None);
    // (A machine without any CA certificates says so at once.)
    let mut stranger = match stranger {
        Ok(v) => v,
        Err(e) => {
            assert!(e.contains("CA"), "{e}");
            return;
        }
    };
    let until = Instant::now() + Duration::from_secs(10);
    while !stranger.status().contains("TLS") {
        assert!(Instant::now() < until, "{}", stranger.status());
        std::thread::sleep(Duration::from_millis(50));
        stranger.poll();
    }
    assert!(!stranger.connected());
    assert!(stranger.sites.is_empty());
}

#[test]
fn a_fall_acknowledged_in_the_viewer_says_who_and_what_at_the_station() {
    use pns_station::model::alerts::{AlertKind, FallCause};
    let dir = fresh_dir("ack-fall");
    let broker = Mosquitto::start(&dir, "allow_anonymous true", "");
    let mut s = Session::new(Feed::None("start".into()), dir.join("wearers.ron"));
    s.set_feed(
        Feed::Demo(Box::new(Demo::new(scenario("falls"), 0.0))),
        Some(dir.join("logs")),
    );
    if let Feed::Demo(d) = &mut s.feed {
        d.speed = 10.0;
    }
    let mut p = publisher(broker.url(), &s, &dir);
    let mut w = Watcher::start(&broker.url(), None, None).expect("viewer");
    run_until(
        &mut s,
        &mut p,
        &mut w,
        30.0,
        "a fall in the viewer",
        |_, _, w| w.alerts().iter().any(|a| a.alert["kind"] == "fall"),
    );
    let fell = w
        .alerts()
        .into_iter()
        .find(|a| a.alert["kind"] == "fall")
        .expect("fall")
        .clone();
    "Nurse Ada".clone_into(&mut w.caregiver);
    assert!(
        w.acknowledge_as(&fell.site, &fell.alert["key"], Some(FallCause::NearMiss)),
        "{}",
        w.message
    );
    run_until(&mut s, &mut p, &mut w, 20.0, "acknowledged", |s, _, _| {
        s.feed.live_station().is_some_and(|st| {
            st.alerts
                .all()
                .any(|a| a.kind == AlertKind::Fall && a.acked_s.is_some())
        })
    });
    let st = s.feed.live_station().expect("station");
    let f = st
        .alerts
        .all()
        .find(|a| a.kind == AlertKind::Fall)
        .and_then(|a| a.fall.clone())
        .expect("fall");
    assert_eq!(
        (f.by.as_str(), f.cause),
        ("Nurse Ada", Some(FallCause::NearMiss))
    );
    let journal = std::fs::read_to_string(
        dir.join("logs")
            .join(pns_station::record::journal::FILE_NAME),
    )
    .expect("journal");
    assert!(journal.contains("by Nurse Ada: near-miss"), "{journal}");
}
