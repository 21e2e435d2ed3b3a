//! The site editor's changes to walls, rooms and wearers.

use super::SiteDoc;
use crate::algo::rooms::{Room, RoomKind};
use crate::sim::scenario::Wearer;

impl SiteDoc {
    // ---- walls, rooms

    /// Adds a wall along these points.
    pub fn add_wall(&mut self, line: Vec<(f64, f64)>) -> Result<(), String> {
        if line.len() < 2 {
            return Err(format!(
                "a wall needs two points or more, not {}",
                line.len()
            ));
        }
        self.edit(|s| {
            s.site.wall_lines.push(line);
            Ok(())
        })
    }

    /// Deletes a drawn wall (by its place in the list).
    pub fn delete_wall(&mut self, i: usize) -> Result<(), String> {
        self.edit(|s| {
            if i >= s.site.wall_lines.len() {
                return Err(format!("no wall {}", i + 1));
            }
            s.site.wall_lines.remove(i);
            Ok(())
        })
    }

    /// Takes the site's walls from an occupancy grid file (the format of
    /// `ble_tracks/occ/`), whose `walkable_cell` value marks free floor; it is read now, so a
    /// grid that cannot be used is refused with the reason.
    pub fn set_walls_grid(&mut self, file: &str, walkable_cell: u8) -> Result<(), String> {
        let spec = crate::model::survey::WallsSpec {
            file: file.trim().to_owned(),
            m_per_px: None,
            origin: (0.0, 0.0),
            walkable_cell,
        };
        crate::model::survey::Walls::load(&spec)?;
        self.edit(|s| {
            s.site.walls = Some(spec);
            Ok(())
        })
    }

    /// Adds a room or zone; refused with the reason when it cannot be used.
    pub fn add_room(
        &mut self,
        name: &str,
        kind: RoomKind,
        polygon: Vec<(f64, f64)>,
    ) -> Result<(), String> {
        let room = Room {
            name: name.trim().to_owned(),
            kind,
            polygon,
            rules: Vec::new(),
        };
        if let Some(p) = room.problem() {
            return Err(p);
        }
        if self
            .site
            .site
            .rooms
            .iter()
            .any(|r| r.name.eq_ignore_ascii_case(&room.name))
        {
            return Err(format!("there is a room {:?} already", room.name));
        }
        self.edit(|s| {
            s.site.rooms.push(room);
            Ok(())
        })
    }

    /// Changes a room (by its place in the list): `f` on it, kept when the room can be used.
    pub fn change_room(&mut self, i: usize, f: impl FnOnce(&mut Room)) -> Result<(), String> {
        self.edit(|s| {
            let r = s
                .site
                .rooms
                .get_mut(i)
                .ok_or_else(|| format!("no room {}", i + 1))?;
            f(r);
            r.name = r.name.trim().to_owned();
            r.problem().map_or(Ok(()), Err)
        })
    }

    /// Deletes a room.
    pub fn delete_room(&mut self, i: usize) -> Result<(), String> {
        self.edit(|s| {
            if i >= s.site.rooms.len() {
                return Err(format!("no room {}", i + 1));
            }
            s.site.rooms.remove(i);
            Ok(())
        })
    }

    // ---- wearers

    /// Adds a wearer with this name and unit address; returns the node id.
    pub fn add_wearer(&mut self, name: &str, hex: &str) -> Result<u16, String> {
        if name.trim().is_empty() {
            return Err("a wearer needs a name".into());
        }
        let address = super::parse_address(hex)?;
        let s = &self.site;
        if s.wearers.iter().any(|w| w.address == address)
            || s.site.beacons.iter().any(|b| b.address == address)
        {
            return Err(format!("address {address:016X} is used already"));
        }
        let used = |i: u16| {
            s.site.beacons.iter().any(|b| b.id == i) || s.wearers.iter().any(|w| w.id == i)
        };
        let id = (1..super::FIRST_BEACON_ID)
            .find(|&i| !used(i))
            .ok_or("no wearer id left")?;
        let name = name.trim().to_owned();
        self.edit(|s| {
            s.wearers.push(Wearer::new(id, &name, address));
            Ok(())
        })?;
        Ok(id)
    }

    /// Changes a wearer (by node id): `f` on it, kept when it follows the rules.
    pub fn change_wearer(&mut self, id: u16, f: impl FnOnce(&mut Wearer)) -> Result<(), String> {
        self.edit(|s| {
            let w = s
                .wearers
                .iter_mut()
                .find(|w| w.id == id)
                .ok_or_else(|| format!("no wearer {id}"))?;
            f(w);
            w.config.stride_mm = (w.stride_m * 1000.0).round() as u16;
            crate::config::ranges::STRIDE_M.check(w.stride_m)?;
            if w.name.trim().is_empty() {
                return Err("a wearer needs a name".into());
            }
            Ok(())
        })
    }

    /// Deletes a wearer.
    pub fn delete_wearer(&mut self, id: u16) -> Result<(), String> {
        self.edit(|s| {
            let n = s.wearers.len();
            s.wearers.retain(|w| w.id != id);
            if s.wearers.len() == n {
                return Err(format!("no wearer {id}"));
            }
            Ok(())
        })
    }
}
