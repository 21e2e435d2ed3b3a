//! The rules of [`super`] on synthetic months.

use super::super::synthetic::month;
use super::*;

#[test]
fn a_slowdown_and_new_night_visits_are_changes_and_an_ordinary_month_has_few() {
    let norms = Norms::default();
    let mut late = Vec::new();
    let mut false_alarms = 0;
    let mut most_of_one = 0;
    for seed in 1..=20 {
        let found = changes(&month(seed, true), &norms);
        let first = |w: u16, rule: Rule| {
            found
                .iter()
                .find(|c| c.wearer == w && c.rule == rule)
                .map(|c| c.date[8..].parse::<u32>().expect("day"))
        };
        // Day 15 is the slowdown's first, day 18 the first night up.
        let slow = first(1, Rule::FewerSteps).expect("the slowdown is seen");
        let nights = first(2, Rule::MoreNightVisits).expect("the nights are seen");
        assert!(slow >= 15 && nights >= 18, "{found:?}");
        late.push((slow - 15, nights - 18));
        false_alarms += found.iter().filter(|c| c.wearer == 3).count();
        let steady = changes(&month(seed, false), &norms);
        false_alarms += steady.len();
        for w in 1..=3 {
            let of = steady.iter().filter(|c| c.wearer == w).count();
            most_of_one = most_of_one.max(of);
        }
    }
    // The night visits within three days of their start, every month (measured: 0–2
    // days). The slowdown (a sixth of the steps gone on its third day, a day's own spread
    // being a tenth) within five days every month, within three in most (measured: 14 of
    // 20, a median of 3 days): not every month, for the information is not there — a
    // slowdown's first three days are 6, 11 and 17 % of the steps, about one day's own
    // spread (`examples/norms_tradeoff` sets the delay against the false changes).
    assert!(late.iter().all(|&(s, n)| s <= 5 && n <= 3), "{late:?}");
    let in_three = late.iter().filter(|l| l.0 <= 3).count();
    assert!(in_three >= 12, "{late:?}");
    // Under one change in two resident-months on ordinary days (measured: 34 in 80):
    // 20 months of three residents, and the unchanged resident of each changed month.
    assert!(
        false_alarms <= 40,
        "{false_alarms} false changes in 80 resident-months"
    );
    // No ordinary resident-month with more than two (measured: two at most).
    assert!(most_of_one <= 2, "{most_of_one} in one resident-month");
}
