//! The rules a scenario or site file must follow, each broken one named.

use super::{Activity, LATEST_START_S, Radio, Scenario, VERSION, Wearer};

impl Scenario {
    /// Every rule a scenario must follow; the first broken one is named.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |v: f64| v.is_finite();
        if self.version > VERSION {
            return Err(format!(
                "version {} is of a newer pns-station (this one reads up to {VERSION})",
                self.version
            ));
        }
        self.site_bounds()?;
        if let Some(n) = &self.site.norms {
            n.check().map_err(|e| format!("norms: {e}"))?;
        }
        for (i, line) in self.site.wall_lines.iter().enumerate() {
            if line.len() < 2 || line.iter().any(|p| !finite(p.0) || !finite(p.1)) {
                return Err(format!(
                    "wall {}: a wall needs two or more points, each a finite number",
                    i + 1
                ));
            }
        }
        let longest = f64::from(super::days::MAX_DAYS) * super::days::DAY_S;
        if !(self.duration_s > 0.0 && self.duration_s <= longest) {
            return Err(format!(
                "duration_s {} must be in (0, {longest}] ({} days)",
                self.duration_s,
                super::days::MAX_DAYS
            ));
        }
        if !(0..=LATEST_START_S).contains(&self.start_unix_s) {
            return Err(format!(
                "start_unix_s {} must be in 0..={LATEST_START_S} (1970 to 2100)",
                self.start_unix_s
            ));
        }
        if !(1.0..=200.0).contains(&self.rate_hz) {
            return Err(format!("rate_hz {} must be in 1..=200", self.rate_hz));
        }
        self.node.validate()?;
        if !matches!(self.api_mode, 1 | 2) {
            return Err(format!("api_mode {} must be 1 or 2", self.api_mode));
        }
        if self.site.beacons.is_empty() {
            return Err("the site has no beacons".into());
        }
        let mut ids = std::collections::HashSet::new();
        let mut addrs = std::collections::HashSet::new();
        for b in &self.site.beacons {
            if !ids.insert(b.id) || !addrs.insert(b.address) {
                return Err(format!(
                    "beacon {} ({}): id or address used twice",
                    b.id, b.name
                ));
            }
            if !finite(b.east_m) || !finite(b.north_m) {
                return Err(format!("beacon {}: position is not finite", b.id));
            }
        }
        self.radio.validate()?;
        for w in &self.wearers {
            if !ids.insert(w.id) || !addrs.insert(w.address) {
                return Err(format!(
                    "wearer {} ({}): id or address used twice",
                    w.id, w.name
                ));
            }
            w.validate()?;
        }
        Ok(())
    }
}

impl Scenario {
    /// The site's sizes and extent within [`crate::limits`]; the first one past its cap is
    /// named.
    fn site_bounds(&self) -> Result<(), String> {
        use crate::limits::{ROOM_POINTS_MAX, SITE_EXTENT_M, SITE_ROOMS_MAX, WALL_POINTS_MAX};
        use crate::model::unknown::{MAX_BEACONS, MAX_WEARERS};
        let site = &self.site;
        let far = |p: (f64, f64)| !(p.0.abs() <= SITE_EXTENT_M && p.1.abs() <= SITE_EXTENT_M);
        let extent = format!("within {SITE_EXTENT_M} m of the map's origin");
        let count = |what: &str, n: usize, max: usize| {
            if n > max {
                Err(format!("{n} {what}: a site lists at most {max}"))
            } else {
                Ok(())
            }
        };
        count("beacons", site.beacons.len(), MAX_BEACONS)?;
        count("wearers", self.wearers.len(), MAX_WEARERS)?;
        count("rooms", site.rooms.len(), SITE_ROOMS_MAX)?;
        count(
            "caregivers",
            site.caregivers.len(),
            crate::limits::SITE_CAREGIVERS_MAX,
        )?;
        if let Some(c) = site.caregivers.iter().find(|c| {
            c.trim().is_empty() || c.chars().count() > crate::limits::CAREGIVER_NAME_MAX_CHARS
        }) {
            return Err(format!(
                "caregivers: \"{}\": a name of 1 to {} characters",
                c.chars().take(40).collect::<String>(),
                crate::limits::CAREGIVER_NAME_MAX_CHARS
            ));
        }
        for b in &site.beacons {
            if far((b.east_m, b.north_m)) {
                return Err(format!(
                    "beacon {} ({}): its position must be {extent}",
                    b.id, b.name
                ));
            }
        }
        for (i, r) in site.rooms.iter().enumerate() {
            let what = format!("room {} ({})", i + 1, r.name);
            if r.polygon.len() > ROOM_POINTS_MAX {
                return Err(format!(
                    "{what}: {} corners, at most {ROOM_POINTS_MAX}",
                    r.polygon.len()
                ));
            }
            if r.polygon.iter().any(|p| far(*p)) {
                return Err(format!("{what}: every corner must be {extent}"));
            }
        }
        let wall_points: usize = site.wall_lines.iter().map(Vec::len).sum();
        if wall_points > WALL_POINTS_MAX {
            return Err(format!(
                "walls: {wall_points} points in all, at most {WALL_POINTS_MAX}"
            ));
        }
        if site.wall_lines.iter().flatten().any(|p| far(*p)) {
            return Err(format!("walls: every point must be {extent}"));
        }
        if let Some(fp) = &site.floor_plan
            && far(fp.origin)
        {
            return Err(format!("floor_plan: its origin must be {extent}"));
        }
        for w in &self.wearers {
            if far(w.start) {
                return Err(format!(
                    "wearer {} ({}): its start must be {extent}",
                    w.id, w.name
                ));
            }
        }
        Ok(())
    }
}

impl Radio {
    /// The radio's rules; the first broken one is named.
    fn validate(&self) -> Result<(), String> {
        let r = self;
        if !(r.exponent > 0.0 && (0.0..1.0).contains(&r.loss) && r.shadowing_db >= 0.0) {
            return Err("radio: exponent must be > 0, loss in [0, 1), shadowing_db >= 0".into());
        }
        if !(r.beacon_offset_db >= 0.0
            && (0.0..=1.0).contains(&r.slow_share)
            && r.slow_s > 0.0
            && (0.0..=1.0).contains(&r.tail_share)
            && r.outside_loss_db >= 0.0)
        {
            return Err(
                "radio: beacon_offset_db >= 0, slow_share and tail_share in [0, 1], slow_s > 0, \
                 outside_loss_db >= 0"
                    .into(),
            );
        }
        Ok(())
    }
}

impl Wearer {
    /// A wearer's rules (beside the uniqueness of ids and addresses); the first broken one
    /// is named.
    fn validate(&self) -> Result<(), String> {
        let stride = crate::config::ranges::STRIDE_M;
        if !stride.contains(self.stride_m) {
            return Err(format!(
                "wearer {}: stride_m {} must be in {}",
                self.id,
                self.stride_m,
                stride.span()
            ));
        }
        if !(1..=2).contains(&self.compasses.len()) {
            return Err(format!("wearer {}: one or two compasses", self.id));
        }
        if let Some(h) = self.charged_every_h
            && !(h > 0.0 && h <= 24.0 * 366.0)
        {
            return Err(format!(
                "wearer {}: charged_every_h {h} must be in (0, 8784] hours",
                self.id
            ));
        }
        if let Err(e) = self.config.check() {
            return Err(format!("wearer {}: config: {e}", self.id));
        }
        for a in &self.schedule {
            let ok = match a {
                Activity::Sit { s }
                | Activity::Lie { s }
                | Activity::WalkInPlace { s }
                | Activity::RunInPlace { s }
                | Activity::TakeOff { s }
                | Activity::Move { s, .. } => *s >= 0.0 && s.is_finite(),
                Activity::Walk { path, laps } => {
                    !path.is_empty()
                        && *laps >= 1
                        && path.iter().all(|p| p.0.is_finite() && p.1.is_finite())
                }
            };
            if !ok {
                return Err(format!("wearer {}: bad schedule item {a:?}", self.id));
            }
        }
        Ok(())
    }
}
