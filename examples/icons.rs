//! Draws the program's icon: the scalable SVG and the hicolor PNGs (16 to 256 px) that the
//! Debian package installs and the window shows, from one description of the shapes, so they
//! cannot drift apart.
//!
//! ```text
//! cargo run --release --example icons    # writes assets/icons/
//! ```
//!
//! The icon: a map pin on a blue-green tile, a wearer's orange dot in its head. Each pixel is
//! the coverage of 8×8 samples, so small sizes stay smooth.

use std::path::Path;

/// The tile's colour, the pin's and the dot's.
const TILE: [u8; 3] = [0x23, 0x62, 0x7a];
const PIN: [u8; 3] = [0xff, 0xff, 0xff];
const DOT: [u8; 3] = [0xf2, 0x8c, 0x28];
/// The shapes, in units of the icon's side.
const CORNER: f64 = 0.18;
const HEAD: (f64, f64, f64) = (0.5, 0.40, 0.24);
const TIP: (f64, f64) = (0.5, 0.88);
const WEARER: f64 = 0.10;
/// Where the pin's sides leave its head (on the lower half of the circle, where the lines
/// from the tip touch it).
fn tangents() -> ((f64, f64), (f64, f64)) {
    let (cx, cy, r) = HEAD;
    let d = (TIP.1 - cy).hypot(TIP.0 - cx);
    let a = (r / d).acos();
    let base = (TIP.1 - cy).atan2(TIP.0 - cx);
    let p = |t: f64| (cx + r * t.cos(), cy + r * t.sin());
    (p(base - a), p(base + a))
}

/// Which colour the point (x, y) of the unit square is, if any.
fn color_at(x: f64, y: f64) -> Option<[u8; 3]> {
    let (cx, cy, radius) = HEAD;
    // The tile: a rounded square.
    let qx = (x - 0.5).abs() - (0.5 - CORNER);
    let qy = (y - 0.5).abs() - (0.5 - CORNER);
    if qx.max(0.0).hypot(qy.max(0.0)) > CORNER {
        return None;
    }
    let in_head = (x - cx).hypot(y - cy) <= radius;
    if (x - cx).hypot(y - cy) <= WEARER {
        return Some(DOT);
    }
    let (left, right) = tangents();
    let in_tail = {
        let side = |p: (f64, f64), q: (f64, f64)| (q.0 - p.0) * (y - p.1) - (q.1 - p.1) * (x - p.0);
        let (s1, s2, s3) = (side(left, right), side(right, TIP), side(TIP, left));
        (s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0) || (s1 <= 0.0 && s2 <= 0.0 && s3 <= 0.0)
    };
    Some(if in_head || in_tail { PIN } else { TILE })
}

fn png(size: u32) -> image::RgbaImage {
    const N: u32 = 8;
    image::RgbaImage::from_fn(size, size, |px, py| {
        let mut sum = [0u32; 4];
        for j in 0..N {
            for i in 0..N {
                let x = (f64::from(px) + (f64::from(i) + 0.5) / f64::from(N)) / f64::from(size);
                let y = (f64::from(py) + (f64::from(j) + 0.5) / f64::from(N)) / f64::from(size);
                if let Some(c) = color_at(x, y) {
                    for k in 0..3 {
                        sum[k] += u32::from(c[k]);
                    }
                    sum[3] += 1;
                }
            }
        }
        if sum[3] == 0 {
            return image::Rgba([0, 0, 0, 0]);
        }
        let n = sum[3];
        let alpha = (255 * n / (N * N)) as u8;
        image::Rgba([
            (sum[0] / n) as u8,
            (sum[1] / n) as u8,
            (sum[2] / n) as u8,
            alpha,
        ])
    })
}

fn svg() -> String {
    let s = 256.0;
    let hex = |c: [u8; 3]| format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
    let (cx, cy, r) = HEAD;
    let (a, b) = tangents();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256" viewBox="0 0 256 256">
  <title>pns-station</title>
  <rect x="0" y="0" width="256" height="256" rx="{corner}" fill="{tile}"/>
  <circle cx="{cx}" cy="{cy}" r="{r}" fill="{pin}"/>
  <polygon points="{ax},{ay} {bx},{by} {tx},{ty}" fill="{pin}"/>
  <circle cx="{cx}" cy="{cy}" r="{w}" fill="{dot}"/>
</svg>
"#,
        corner = CORNER * s,
        tile = hex(TILE),
        pin = hex(PIN),
        dot = hex(DOT),
        cx = cx * s,
        cy = cy * s,
        r = r * s,
        w = WEARER * s,
        ax = (a.0 * s * 100.0).round() / 100.0,
        ay = (a.1 * s * 100.0).round() / 100.0,
        bx = (b.0 * s * 100.0).round() / 100.0,
        by = (b.1 * s * 100.0).round() / 100.0,
        tx = TIP.0 * s,
        ty = TIP.1 * s,
    )
}

fn main() -> anyhow::Result<()> {
    let root = Path::new("assets/icons/hicolor");
    for size in [16, 24, 32, 48, 64, 128, 256] {
        let dir = root.join(format!("{size}x{size}/apps"));
        std::fs::create_dir_all(&dir)?;
        let path = dir.join("pns-station.png");
        png(size).save(&path)?;
        println!("{}", path.display());
    }
    let dir = root.join("scalable/apps");
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("pns-station.svg");
    std::fs::write(&path, svg())?;
    println!("{}", path.display());
    Ok(())
}
