//! A simulated month, day by day and resident by resident.
//!
//! * `cargo run --release --example month -- plan SCENARIO`: each wearer's expanded schedule
//!   per day, from its estimate on the clock: wake-up, bedtime, steps, night visits to the
//!   bathroom;
//! * `cargo run --release --example month -- truth DIR`: the truth of a folder written by
//!   `simulate --out-dir`: each wearer's true steps per day and the night visits to the
//!   bathroom the true track shows (entries into a bathroom between 23:00 and 06:00, counted
//!   in the day whose morning the night ends on).

use std::collections::BTreeMap;
use std::path::Path;

use pns_station::algo::rooms::{RoomKind, room_at};
use pns_station::sim::scenario::Scenario;
use pns_station::sim::scenario::days::by_day;
use pns_station::sim::truth::Truth;

fn hm(s: Option<f64>) -> String {
    s.map_or_else(
        || "-".to_owned(),
        |s| format!("{:02}:{:02}", (s / 3600.0) as u32, (s / 60.0) as u32 % 60),
    )
}

fn plan(path: &Path) {
    let s = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    let rooms = &s.site.rooms;
    let bath = |p: (f64, f64)| {
        room_at(rooms, p.0, p.1).is_some_and(|i| rooms[i].kind == RoomKind::Bathroom)
    };
    let count = (s.duration_s / 86_400.0).ceil() as u32;
    let days: Vec<_> = s
        .wearers
        .iter()
        .map(|w| by_day(w, &w.schedule, bath, count))
        .collect();
    print!("| day |");
    for w in &s.wearers {
        print!(" {} wake, bed, steps, night visits |", w.name);
    }
    println!();
    for d in 0..count as usize {
        print!("| {} |", d + 1);
        for p in &days {
            let p = p[d];
            print!(
                " {} {} {:.0} {} |",
                hm(p.wake_s),
                hm(p.bed_s),
                p.steps,
                p.night_visits
            );
        }
        println!();
    }
}

/// Per wearer, per day (from the log's start): true steps and night entries into a bathroom.
fn truth(dir: &Path) {
    let mut logs: Vec<_> = std::fs::read_dir(dir)
        .expect("the folder")
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.to_string_lossy().ends_with(".pnslog"))
        .collect();
    logs.sort();
    let site = Scenario::load(&pns_station::app::site_path(&logs[0])).expect("the site");
    let rooms = &site.site.rooms;
    let names: BTreeMap<u16, String> = site
        .wearers
        .iter()
        .map(|w| (w.id, w.name.clone()))
        .collect();
    print!("| day | date |");
    for n in names.values() {
        print!(" {n} steps | {n} night visits |");
    }
    println!();
    // A night's entries before midnight count in the next day.
    let mut carry: BTreeMap<u16, u32> = BTreeMap::new();
    for (d, log) in logs.iter().enumerate() {
        let t = Truth::beside(log).expect("the truth beside the log");
        let date = jiff::Timestamp::from_second(t.start_unix_s).expect("date");
        print!("| {} | {} |", d + 1, date.strftime("%Y-%m-%d"));
        let mut next: BTreeMap<u16, u32> = BTreeMap::new();
        for &id in names.keys() {
            let steps = t.step_times.iter().filter(|s| s.0 == id).count();
            let (mut was_in, mut visits) = (None, carry.get(&id).copied().unwrap_or(0));
            for p in t.track.iter().filter(|p| p.wearer == id) {
                let inside = room_at(rooms, p.east_m, p.north_m)
                    .is_some_and(|i| rooms[i].kind == RoomKind::Bathroom);
                // The day's first point is where the day before left the wearer.
                let Some(was) = was_in.replace(inside) else {
                    continue;
                };
                let was_in = was;
                let h = p.t_s.rem_euclid(86_400.0) / 3600.0;
                if inside && !was_in && h < 6.0 {
                    visits += 1;
                } else if inside && !was_in && h >= 23.0 {
                    *next.entry(id).or_default() += 1;
                }
            }
            print!(" {steps} | {visits} |");
        }
        println!();
        carry = next;
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1..3) {
        Some([what, path]) if what == "plan" => plan(Path::new(path)),
        Some([what, path]) if what == "truth" => truth(Path::new(path)),
        _ => eprintln!("usage: month plan SCENARIO | month truth DIR"),
    }
}
