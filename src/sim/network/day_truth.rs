//! The truth of a long run taken a part at a time (a day of a month, beside that day's log):
//! each part a truth of its own, as a run of just that part would have written it, so that
//! the month is never held whole.

use super::Simulation;
use crate::sim::truth::{Truth, TruthPoint};

/// Where the truth was last cut, and what each wearer had done by then.
#[derive(Clone, Debug, Default)]
pub(super) struct Taken {
    /// Scenario s.
    at_s: f64,
    /// Per wearer (in the scenario's order): the minutes of `minute_motion` taken, the true
    /// steps and the firmware's step total.
    minutes: Vec<usize>,
    body_steps: Vec<u64>,
    unit_steps: Vec<u32>,
}

impl Simulation {
    /// The truth from the last cut (or the start) to `at_s`, scenario s (run the simulation to
    /// it first), as a truth of its own: it starts at the last cut (`start_unix_s` is then's),
    /// its times and minutes count from there, its track's steps and the firmware's
    /// `final_step_total` are those of the part, and its track begins where each wearer was.
    /// What follows begins a new part at `at_s`.
    pub fn take_truth_until(&mut self, at_s: f64) -> Truth {
        let n = self.wearers.len();
        let t = &mut self.taken;
        t.minutes.resize(n, 0);
        t.body_steps.resize(n, 0);
        t.unit_steps.resize(n, 0);
        let from = t.at_s;
        let mut part = std::mem::replace(&mut self.truth, Truth::new(&self.scenario));
        part.start_unix_s = self.scenario.start_unix_s + from.round() as i64;
        let index: std::collections::HashMap<u16, usize> = self
            .wearers
            .iter()
            .enumerate()
            .map(|(i, w)| (w.spec.id, i))
            .collect();
        for p in &mut part.track {
            p.t_s -= from;
            let k = index.get(&p.wearer).copied().unwrap_or(0);
            p.steps = p.steps.saturating_sub(t.body_steps[k]);
        }
        for s in &mut part.step_times {
            s.1 -= from;
        }
        for m in &mut part.messages {
            m.t_s -= from;
        }
        for m in &mut part.moves {
            m.1 -= from;
        }
        let minute0 = (from / 60.0).round() as usize;
        for (i, w) in self.wearers.iter().enumerate() {
            for (m, motion) in w.minute_motion.iter().enumerate().skip(t.minutes[i]) {
                part.minute_motion.push((
                    w.spec.id,
                    m.saturating_sub(minute0) as u32,
                    format!("{motion:?}").to_lowercase(),
                ));
            }
            part.final_step_total
                .push((w.spec.id, w.unit.step_total().wrapping_sub(t.unit_steps[i])));
            t.minutes[i] = w.minute_motion.len();
            t.body_steps[i] = w.body.steps();
            t.unit_steps[i] = w.unit.step_total();
            self.truth.track.push(TruthPoint {
                t_s: at_s,
                wearer: w.spec.id,
                east_m: w.east_m,
                north_m: w.north_m,
                steps: w.body.steps(),
            });
        }
        self.truth
            .beacon_offsets_db
            .clone_from(&part.beacon_offsets_db);
        t.at_s = at_s;
        part
    }
}
