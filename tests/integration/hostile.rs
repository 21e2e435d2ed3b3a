//! What a hostile radio, a full disk or a bad file does to the station (issue 13), one probe a
//! test at test size.

use std::os::unix::fs::PermissionsExt as _;
use std::path::{Path, PathBuf};

fn fresh_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pns-hostile-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn mode_of(p: &Path) -> u32 {
    std::fs::metadata(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .permissions()
        .mode()
        & 0o777
}

/// Every file under `dir` is 0600 and every folder 0700.
fn assert_private(dir: &Path) {
    let mut stack = vec![dir.to_path_buf()];
    let mut files = 0;
    while let Some(d) = stack.pop() {
        assert_eq!(mode_of(&d), 0o700, "{} is not 0700", d.display());
        for e in std::fs::read_dir(&d).expect("read").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files += 1;
                assert_eq!(mode_of(&p), 0o600, "{} is not 0600", p.display());
            }
        }
    }
    assert!(files > 0, "nothing was written under {}", dir.display());
}

#[test]
fn logs_journals_settings_and_reports_are_private() {
    let root = fresh_dir("private");
    let station_dir = root.join("config").join("pns-station");
    // Settings, through a session, as the GUI's Apply writes them.
    let log = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sample-logs/square-walk.pnslog");
    let mut s = pns_station::app::Session::new(
        pns_station::app::Feed::None("test".into()),
        station_dir.join("wearers.ron"),
    );
    s.open_log(&log);
    let mut c = s.feed.station().expect("station").wearers[&1].config.clone();
    c.stride_m = 0.75;
    let said = s.apply_settings(c);
    assert!(said.starts_with("Applied and saved"), "{said}");
    // A day report.
    s.export_report();
    assert!(s.report_message.contains("written"), "{}", s.report_message);
    // A recorder's log and an alert journal, in the logs folder.
    let logs = station_dir.join("logs");
    let mut r = pns_station::record::writer::Recorder::new(
        &logs,
        pns_station::protocol::xbee::ApiMode::Escaped,
        "test",
    )
    .expect("recorder");
    r.write(1_772_495_998.0, &[0x7E, 0x00]).expect("write");
    drop(r);
    let mut j = pns_station::record::journal::Journal::open_in(&logs).expect("journal");
    let st = s.feed.station().expect("station");
    if let Some(a) = st.alerts.list.first() {
        j.append(&pns_station::record::journal::JournalEntry::of(
            a,
            pns_station::record::journal::JournalEvent::Raised,
            a.raised_s,
        ))
        .expect("append");
    }
    assert_private(&root.join("config"));
}
