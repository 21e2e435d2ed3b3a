//! The search for a walk's soft last steps (item 9 of the module above).

/// How far from one step interval after the last step a soft last step's bounce may be, as a
/// share of the interval (below ⅓, so that one window ends before the next begins).
pub(super) const TAIL_WINDOW: f64 = 0.3;

/// A soft last step's bounce stands above the mean, and above the trough before it, by this
/// share of the trigger level.
pub(super) const TAIL_LEVEL: f64 = 0.5;

/// Soft last steps of a walk at most: a walk comes to a stop within two steps (and the search
/// holds the end of the walk back by at most two step intervals and a bit).
const MAX_TAIL: usize = 2;

/// The search for a walk's last, soft steps: after each firm step, the next bounce is looked
/// for one step interval on (within [`TAIL_WINDOW`] of it), and after a soft one found, the
/// next. A walk that goes on throws them away (a firm step came, and a gap of two intervals is
/// filled by the rule of item 8); a walk that ends counts them.
#[derive(Clone, Debug)]
pub(super) struct Tail {
    /// The bounce's level and the window (shares of the trigger level and the step
    /// interval); none: no soft last steps are looked for.
    rule: Option<(f64, f64)>,
    /// Still looking.
    pub(super) open: bool,
    /// The last step (firm or soft), s.
    anchor_s: f64,
    /// The lowest signal since the anchor, g.
    low: f64,
    /// The highest signal in the window so far: time, value, trigger level then, and the lowest
    /// signal between the anchor and it.
    best: Option<(f64, f64, f64, f64)>,
    /// The lowest signal since the best, g.
    low_since_best: f64,
    /// Whether the best is the window's first sample (still rising into the window), and
    /// whether it is its latest (still rising out of it).
    best_first: bool,
    best_last: bool,
    /// Samples seen in the window.
    in_window: u32,
    /// Soft steps found, s.
    pub(super) found: Vec<f64>,
}

impl Tail {
    pub(super) fn new(rule: Option<(f64, f64)>) -> Self {
        Self {
            rule,
            open: false,
            anchor_s: 0.0,
            low: f64::INFINITY,
            best: None,
            low_since_best: f64::INFINITY,
            best_first: false,
            best_last: false,
            in_window: 0,
            found: Vec::new(),
        }
    }

    pub(super) fn restart(&mut self, anchor_s: f64) {
        self.open = self.rule.is_some();
        self.anchor_s = anchor_s;
        self.low = f64::INFINITY;
        self.best = None;
        self.in_window = 0;
        self.found.clear();
    }

    /// Feeds the signal `d` at `t_s` with trigger level `h`, in a walk of step interval `step_s`.
    pub(super) fn push(&mut self, t_s: f64, d: f64, h: f64, step_s: f64) {
        let Some((level_share, window)) = self.rule.filter(|_| self.open) else {
            return;
        };
        self.low = self.low.min(d);
        self.low_since_best = self.low_since_best.min(d);
        let lo = self.anchor_s + (1.0 - window) * step_s;
        let hi = self.anchor_s + (1.0 + window) * step_s;
        if t_s < lo {
            return;
        }
        if t_s < hi {
            self.best_last = false;
            if self.best.is_none_or(|b| d > b.1) {
                self.best = Some((t_s, d, h, self.low));
                self.low_since_best = d;
                self.best_first = self.in_window == 0;
                self.best_last = true;
            }
            self.in_window += 1;
            return;
        }
        // The window is over: a bounce is a peak inside it (not the rise into or out of
        // it) that stands above the mean and above the trough before it by a share of the
        // trigger level.
        let step = self.best.filter(|&(_, v, level, trough)| {
            !self.best_first
                && !self.best_last
                && v > level_share * level
                && v - trough > level_share * level
        });
        match step {
            Some((t, ..)) => {
                self.found.push(t);
                self.anchor_s = t;
                self.low = self.low_since_best;
                self.best = None;
                self.in_window = 0;
                self.open = self.found.len() < MAX_TAIL;
            }
            None => self.open = false,
        }
    }
}
