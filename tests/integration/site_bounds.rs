//! A site's inputs are bounded: its file and its survey by size, its beacons, wearers, rooms,
//! corners and wall points by count, and every position by its distance from the map's
//! origin; a cap that is hit is named with the file and the item, never passed in silence.

use pns_station::sim::scenario::Scenario;

use crate::util::scenario;

fn dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("pns-site-bounds-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("dir");
    d
}

/// The error loading `s` written to a file says, or "" when it loads.
fn refusal(tag: &str, s: &Scenario) -> String {
    let path = dir(tag).join("site.ron");
    let text = ron::ser::to_string_pretty(s, ron::ser::PrettyConfig::default()).expect("ron");
    std::fs::write(&path, text).expect("write");
    match Scenario::load(&path) {
        Ok(_) => String::new(),
        Err(e) => {
            let e = e.to_string();
            assert!(e.contains(&path.display().to_string()), "{e}");
            e
        }
    }
}

#[test]
fn sizes_counts_and_positions_past_their_caps_are_named() {
    let base = scenario("care-home-day");
    assert_eq!(refusal("ok", &base), "");
    let mut s = base.clone();
    let r = s.site.rooms[0].clone();
    s.site.rooms[0].polygon = (0..2000)
        .map(|i| {
            let a = f64::from(i) / 2000.0 * std::f64::consts::TAU;
            (5.0 + a.cos(), 5.0 + a.sin())
        })
        .collect();
    let e = refusal("corners", &s);
    assert!(
        e.contains(&format!("room 1 ({})", r.name)) && e.contains("2000 corners"),
        "{e}"
    );
    let mut s = base.clone();
    s.site.rooms = vec![r.clone(); 600];
    assert!(refusal("rooms", &s).contains("600 rooms"));
    let mut s = base.clone();
    s.site.beacons[1].east_m = 1e30;
    let e = refusal("far", &s);
    assert!(
        e.contains(&format!("beacon {}", s.site.beacons[1].id)) && e.contains("10000 m"),
        "{e}"
    );
    let mut s = base.clone();
    s.site.wall_lines = vec![vec![(0.0, 0.0); 1000]; 101];
    assert!(refusal("walls", &s).contains("101000 points"));
    let mut s = base.clone();
    s.site.caregivers = vec!["Nurse".into(); 1001];
    assert!(refusal("caregivers", &s).contains("1001 caregivers"));
    let mut s = base.clone();
    s.site.caregivers = vec!["x".repeat(81)];
    assert!(refusal("caregiver", &s).contains("a name of 1 to 80 characters"));
}

#[test]
fn a_site_file_or_a_survey_past_its_size_cap_is_refused_before_it_is_read() {
    let d = dir("size");
    // A sparse file: gigabytes that cost no disk and are never read.
    let big = d.join("site.ron");
    std::fs::File::create(&big)
        .expect("create")
        .set_len(1 << 30)
        .expect("len");
    let t = std::time::Instant::now();
    let e = Scenario::load(&big).expect_err("refused").to_string();
    assert!(
        e.contains("more than 16 MB") && e.contains("site.ron"),
        "{e}"
    );
    // (Refused from its size: nothing of the gigabyte was read.)
    assert!(t.elapsed() < std::time::Duration::from_secs(5));
    // A site naming a survey of a gigabyte: the site is used, the survey is not, and it says so.
    let mut s = scenario("care-home-day");
    s.site.survey_file = Some("survey.ron".into());
    let path = d.join("with-survey.ron");
    let text = ron::ser::to_string_pretty(&s, ron::ser::PrettyConfig::default()).expect("ron");
    std::fs::write(&path, text).expect("write");
    std::fs::File::create(d.join("survey.ron"))
        .expect("create")
        .set_len(1 << 30)
        .expect("len");
    let loaded = Scenario::load(&path).expect("the site loads");
    assert!(loaded.site.survey.is_none());
    let notes = loaded.load_notes.join("; ");
    assert!(
        notes.contains("survey.ron") && notes.contains("more than 64 MB"),
        "{notes}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A disk that fills while a report is written (the third file fails) leaves the older
/// report of the day whole and no temporary file; a report that can be written replaces the
/// older one as a set.
#[test]
fn a_report_on_a_disk_that_fills_leaves_the_older_set_whole() {
    let d = dir("report");
    let sc = scenario("square-walk");
    let mut st = pns_station::sim::scenario::station_for(&sc);
    let mode = pns_station::protocol::xbee::ApiMode::from_ap(sc.api_mode).expect("mode");
    let mut dec = pns_station::protocol::Decoder::new(mode);
    let t0 = sc.start_unix_s as f64;
    let mut sim = pns_station::sim::network::Simulation::new(sc);
    sim.run_until(f64::INFINITY);
    st.ingest(&mut dec, t0 + 600.0, &sim.take_wire());
    let older = pns_station::report::DayReport::of(&st, t0);
    let first = older.write(&d).expect("the first report");
    let before: Vec<Vec<u8>> = first
        .iter()
        .map(|p| std::fs::read(p).expect("read"))
        .collect();
    // The same day again, with a wearer renamed: other bytes.
    let mut changed = st.clone();
    for w in changed.wearers.values_mut() {
        w.config.name = format!("{} (renamed)", w.config.name);
    }
    let newer = pns_station::report::DayReport::of(&changed, t0);
    let mut n = 0;
    let e = newer
        .write_with(&d, |path, bytes| {
            n += 1;
            if n == 3 {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::StorageFull,
                    "disk full",
                ));
            }
            pns_station::files::write_synced(path, bytes)
        })
        .expect_err("the disk filled");
    assert_eq!(e.kind(), std::io::ErrorKind::StorageFull);
    let after: Vec<Vec<u8>> = first
        .iter()
        .map(|p| std::fs::read(p).expect("read"))
        .collect();
    assert!(before == after, "the older report changed");
    let names: Vec<String> = std::fs::read_dir(&d)
        .expect("dir")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), first.len(), "{names:?}");
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
    // Written whole, it replaces the older set.
    let second = newer.write(&d).expect("the second report");
    assert_eq!(second, first);
    let wearers = std::fs::read_to_string(
        second
            .iter()
            .find(|p| p.to_string_lossy().ends_with("-wearers.csv"))
            .expect("csv"),
    )
    .expect("read");
    assert!(wearers.contains("(renamed)"));
    let _ = std::fs::remove_dir_all(&d);
}

/// A site and its survey saved as a pair: a new survey goes to a file of its own before the
/// site names it, so a save cut off between them (injected: the site's temporary file cannot
/// be made) leaves the old site with its old survey; a save that ends leaves the new pair,
/// and the old survey file is gone.
#[test]
fn a_site_and_its_survey_are_saved_as_a_pair() {
    use pns_station::config::site_doc::SiteDoc;
    let d = dir("pair");
    let path = d.join("site.ron");
    let sc = scenario("care-home-day");
    let shipped = pns_station::model::survey::RadioSurvey::load(
        &crate::gui::root().join("assets/sites/tetam/survey.ron"),
    )
    .expect("survey");
    let mut doc = SiteDoc::of(&path, sc);
    doc.use_survey(&shipped).expect("survey");
    doc.save().expect("first save");
    let old_site = std::fs::read(&path).expect("site");
    let old_survey = std::fs::read(d.join("survey.ron")).expect("survey.ron");
    // Another survey; the save is cut off after the survey is written.
    let mut other = shipped.clone();
    other.p0_dbm -= 3.0;
    doc.use_survey(&other).expect("survey");
    std::fs::create_dir(d.join("site.ron.tmp")).expect("block the site's rename");
    assert!(doc.save().is_err());
    assert_eq!(std::fs::read(&path).expect("site"), old_site);
    assert_eq!(
        std::fs::read(d.join("survey.ron")).expect("survey"),
        old_survey
    );
    let loaded = Scenario::load(&path).expect("the old pair");
    assert_eq!(loaded.site.survey.as_ref(), Some(&shipped));
    // Saved whole: the new pair, and the old survey file gone.
    std::fs::remove_dir(d.join("site.ron.tmp")).expect("unblock");
    doc.save().expect("second save");
    let loaded = Scenario::load(&path).expect("the new pair");
    assert_eq!(loaded.site.survey.as_ref(), Some(&other));
    let named = loaded.site.survey_file.clone().expect("named");
    assert!(
        named.starts_with("survey-") && d.join(&named).is_file(),
        "{named}"
    );
    assert!(!d.join("survey.ron").exists());
    let _ = std::fs::remove_dir_all(&d);
}
