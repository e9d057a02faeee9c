//! Per-robot calibration: how one robot's raw sensor values map onto the [0, 1] readings (and
//! centimetres) the controllers expect, and the settings of its range-and-bearing board.
//!
//! A calibration directory holds up to four TOML files; a missing file leaves that sensor at the
//! defaults below (the loader says which). Arrays are in the order of [`crate::Readings`]
//! (proximity and light: 0 = front left, counter-clockwise; ground: left, centre, right), not in
//! the hardware order of the base.
//!
//! ```toml
//! # proximity.toml: raw values (ambient minus lit ADC reading, within ±4095)
//! base = [52, 40, 38, 45, 61, 44, 39, 50]          # mean with nothing within 10 cm
//! max = [3600, 3450, 3500, 3300, 3400, 3550, 3600, 3700]   # largest, touching a wall
//! disabled = [false, false, false, false, false, false, false, false]   # optional
//!
//! # light.toml: x = 4096 − raw ambient ADC reading (higher is brighter)
//! base = [120, 90, 110, 100, 95, 105, 115, 130]  # smallest x seen spinning under room light
//! disabled = [...]                               # optional
//!
//! # ground.toml: raw 16-bit ground-module values
//! black = [310, 295, 320]                        # mean on black
//! white = [880, 860, 900]                        # mean on white
//! disabled = [false, false, false]               # optional
//!
//! # range-and-bearing.toml
//! k = 0.0867438559        # range_cm = k · exp(9.06422181283387 − 0.00565074879677167 · raw)
//! bearing = "signed"      # or "unsigned" (argos3-epuck's reading, see docs/semantics.md)
//! tx_power = 115          # board register 12: 0 = longest range, 255 = shortest
//! packets_per_step = 5    # most packets taken from the board per control step
//! sends_per_step = 5      # how many times each step's payload is queued for sending
//! ```
//!
//! Proximity value = (clamp(raw, base, max) − base) / (max − base); light = (clamp(x, base,
//! 4096) − base) / (4096 − base); ground = (clamp(raw, black, white) − black) / (white − black);
//! a disabled sensor reads 0. These are argos3-epuck's conversions
//! (`real_epuck_{proximity,light,ground}_sensor.cpp`).

use std::path::Path;

use serde::Deserialize;

use super::base::{MAX_RAW_LIGHT, MAX_RAW_PROXIMITY};
use crate::limits::Shown;

/// `a` of the range formula (argos3-epuck).
pub const RANGE_A: f64 = 9.064_221_812_833_87;
/// `b` of the range formula (argos3-epuck).
pub const RANGE_B: f64 = -0.005_650_748_796_771_67;
/// argos3-epuck's default `k`.
pub const DEFAULT_K: f64 = 0.086_743_855_9;
/// The largest `k` taken: a range of 863 m at the board's strongest signal, far beyond any
/// robot's (a larger one is a mistake, and overflows the f32 range beyond 4·10³⁴).
pub const MAX_K: f64 = 10.0;

/// Proximity calibration.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Proximity {
    /// Raw value with nothing near, per reading.
    pub base: [f64; 8],
    /// Raw value touching an obstacle, per reading.
    pub max: [f64; 8],
    /// Sensors that always read 0.
    #[serde(default)]
    pub disabled: [bool; 8],
}

/// Light calibration.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// The darkest x = 4096 − raw seen under ambient light, per reading.
    pub base: [f64; 8],
    /// Sensors that always read 0.
    #[serde(default)]
    pub disabled: [bool; 8],
}

/// Ground calibration.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// Raw value on black, left, centre, right.
    pub black: [f64; 3],
    /// Raw value on white.
    pub white: [f64; 3],
    /// Sensors that always read 0.
    #[serde(default)]
    pub disabled: [bool; 3],
}

/// How the board's 16-bit bearing register is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BearingEncoding {
    /// As the board's firmware writes it: a signed radians × 10⁴ (our default).
    Signed,
    /// As argos3-epuck reads it: unsigned, so a bearing θ < 0 reads as 6.5536 + θ, i.e.
    /// θ + 0.2704 rad once normalised. For reproducing runs of the reference stack.
    Unsigned,
}

/// Range-and-bearing calibration and board settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RangeAndBearing {
    /// Scale of the range formula.
    pub k: f64,
    /// How bearings are read.
    pub bearing: BearingEncoding,
    /// Transmission power register value (argos3-epuck's default 115).
    pub tx_power: u8,
    /// Most packets read from the board per control step. argos3-epuck reads one every 20 ms,
    /// five per 100 ms step; the board keeps up to 10 and drops newer ones when full.
    pub packets_per_step: u8,
    /// How many times per step the payload is queued for sending (argos3-epuck re-sends it
    /// every 20 ms: five times per step; one frame takes 15.6 ms on air).
    pub sends_per_step: u8,
}

impl Default for RangeAndBearing {
    fn default() -> Self {
        RangeAndBearing {
            k: DEFAULT_K,
            bearing: BearingEncoding::Signed,
            tx_power: 115,
            packets_per_step: 5,
            sends_per_step: 5,
        }
    }
}

impl Default for Proximity {
    fn default() -> Self {
        Proximity { base: [0.0; 8], max: [4095.0; 8], disabled: [false; 8] }
    }
}

impl Default for Light {
    fn default() -> Self {
        Light { base: [0.0; 8], disabled: [false; 8] }
    }
}

impl Default for Ground {
    fn default() -> Self {
        Ground { black: [0.0; 3], white: [1000.0; 3], disabled: [false; 3] }
    }
}

/// One robot's calibration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Calibration {
    /// Proximity sensors.
    pub proximity: Proximity,
    /// Light sensors.
    pub light: Light,
    /// Ground sensors.
    pub ground: Ground,
    /// Range-and-bearing board.
    pub range_and_bearing: RangeAndBearing,
}

/// A calibration file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("calibration file {file}: {message}")]
pub struct CalibrationError {
    /// Which file.
    pub file: String,
    /// What is wrong, and where.
    pub message: String,
}

/// The file names of a calibration directory.
pub const FILES: [&str; 4] = ["proximity.toml", "light.toml", "ground.toml", "range-and-bearing.toml"];

/// Most bytes a calibration file may have (they are a few lines).
const MAX_CALIBRATION_BYTES: u64 = 64 * 1024;

fn read<T: for<'de> Deserialize<'de>>(
    dir: &Path,
    name: &'static str,
    missing: &mut Vec<&'static str>,
) -> Result<Option<T>, CalibrationError> {
    let path = dir.join(name);
    let file = crate::host::shown(&path);
    // A FIFO would hold the robot in `open`, deaf to signals, and /dev/zero fill its memory.
    if std::fs::metadata(&path).is_ok_and(|m| !m.is_file()) {
        return Err(CalibrationError { file, message: "not a regular file".into() });
    }
    let text = crate::host::read_bounded(&path, MAX_CALIBRATION_BYTES).and_then(|bytes| {
        String::from_utf8(bytes).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
    });
    match text {
        Ok(text) => toml::from_str(&text)
            .map(Some)
            // The parser's lines (the place, the line quoted, a caret under the mistake) stay
            // lines: flattened, they ran together with their `|` gutters (twentieth probe).
            .map_err(|e| CalibrationError { file, message: e.to_string().trim_end().to_string() }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            missing.push(name);
            Ok(None)
        }
        Err(e) => Err(CalibrationError { file, message: e.to_string() }),
    }
}

impl Calibration {
    /// Reads the calibration in `dir`; also returns the files that were missing (their sensors
    /// keep the defaults).
    pub fn load(dir: &Path) -> Result<(Calibration, Vec<&'static str>), CalibrationError> {
        let mut missing = Vec::new();
        let c = Calibration {
            proximity: read(dir, FILES[0], &mut missing)?.unwrap_or_default(),
            light: read(dir, FILES[1], &mut missing)?.unwrap_or_default(),
            ground: read(dir, FILES[2], &mut missing)?.unwrap_or_default(),
            range_and_bearing: read(dir, FILES[3], &mut missing)?.unwrap_or_default(),
        };
        c.check().map_err(|(file, message)| CalibrationError { file: crate::host::shown(&dir.join(file)), message })?;
        Ok((c, missing))
    }

    /// Checks that every conversion is defined and within what the hardware can give: raw
    /// proximity values within ±4095 (the base's 12-bit differences) with `max > base`, light
    /// `base` within 0..=4095, ground values within 0..=65535 with `white > black`, `k` in
    /// (0, [`MAX_K`]], and at least one packet and one send per step.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let within = |file, name: &str, i: usize, v: f64, (lo, hi): (i32, i32)| {
            if (f64::from(lo)..=f64::from(hi)).contains(&v) {
                Ok(())
            } else {
                Err((file, format!("{name}[{i}] = {} must be from {lo} to {hi}", Shown(v))))
            }
        };
        let proximity = (-i32::from(MAX_RAW_PROXIMITY), i32::from(MAX_RAW_PROXIMITY));
        for i in 0..8 {
            let (b, m) = (self.proximity.base[i], self.proximity.max[i]);
            within(FILES[0], "base", i, b, proximity)?;
            within(FILES[0], "max", i, m, proximity)?;
            if !(m > b) {
                return Err((
                    FILES[0],
                    format!("max[{i}] = {} must be greater than base[{i}] = {}", Shown(m), Shown(b)),
                ));
            }
            within(FILES[1], "base", i, self.light.base[i], (0, i32::from(MAX_RAW_LIGHT)))?;
        }
        for i in 0..3 {
            let (b, w) = (self.ground.black[i], self.ground.white[i]);
            within(FILES[2], "black", i, b, (0, i32::from(u16::MAX)))?;
            within(FILES[2], "white", i, w, (0, i32::from(u16::MAX)))?;
            if !(w > b) {
                return Err((
                    FILES[2],
                    format!("white[{i}] = {} must be greater than black[{i}] = {}", Shown(w), Shown(b)),
                ));
            }
        }
        let rab = &self.range_and_bearing;
        if !(rab.k > 0.0 && rab.k <= MAX_K) {
            return Err((
                FILES[3],
                format!("k = {} must be above 0 and at most {MAX_K} (argos3-epuck's: {DEFAULT_K})", Shown(rab.k)),
            ));
        }
        if rab.packets_per_step == 0 || rab.sends_per_step == 0 {
            return Err((FILES[3], "packets_per_step and sends_per_step must be at least 1".into()));
        }
        Ok(())
    }

    /// Proximity readings from the base's raw values (hardware order in, reading order out).
    pub fn proximity(&self, raw: &[i16; 8]) -> [f32; 8] {
        let p = &self.proximity;
        let mut out = [0.0; 8];
        for (hw, &r) in raw.iter().enumerate() {
            let j = super::base::reading_index(hw);
            if !p.disabled[j] {
                out[j] = unit(f64::from(r), p.base[j], p.max[j]);
            }
        }
        out
    }

    /// Light readings from the base's raw ambient values (hardware order in, reading order out).
    pub fn light(&self, raw: &[i16; 8]) -> [f32; 8] {
        let l = &self.light;
        let mut out = [0.0; 8];
        for (hw, &r) in raw.iter().enumerate() {
            let j = super::base::reading_index(hw);
            if !l.disabled[j] {
                out[j] = unit(4096.0 - f64::from(r), l.base[j], 4096.0);
            }
        }
        out
    }

    /// Ground readings from the module's raw values (left, centre, right).
    pub fn ground(&self, raw: &[u16; 3]) -> [f32; 3] {
        let g = &self.ground;
        std::array::from_fn(|i| if g.disabled[i] { 0.0 } else { unit(f64::from(raw[i]), g.black[i], g.white[i]) })
    }

    /// Range in cm from the board's raw range (larger raw is closer).
    pub fn range_cm(&self, raw: u16) -> f32 {
        (self.range_and_bearing.k * (RANGE_A + RANGE_B * f64::from(raw)).exp()) as f32
    }

    /// Bearing in radians from the board's raw bearing register pair.
    pub fn bearing_rad(&self, raw: u16) -> f32 {
        let value = match self.range_and_bearing.bearing {
            BearingEncoding::Signed => f64::from(raw as i16),
            BearingEncoding::Unsigned => f64::from(raw),
        } * 1e-4;
        // argos3-epuck normalises to (−π, π] after reading.
        crate::sensors::normalize_angle(value) as f32
    }

    // The inverses, for emulators: the raw values a board would report for given readings.

    /// Raw proximity values (hardware order) for readings `v` (reading order).
    pub fn proximity_raw(&self, v: &[f32; 8]) -> [i16; 8] {
        std::array::from_fn(|hw| {
            let j = super::base::reading_index(hw);
            let p = &self.proximity;
            (p.base[j] + f64::from(v[j]).clamp(0.0, 1.0) * (p.max[j] - p.base[j])).round() as i16
        })
    }

    /// Raw ambient-light values (hardware order) for readings `v`.
    pub fn light_raw(&self, v: &[f32; 8]) -> [i16; 8] {
        std::array::from_fn(|hw| {
            let j = super::base::reading_index(hw);
            let base = self.light.base[j];
            let x = base + f64::from(v[j]).clamp(0.0, 1.0) * (4096.0 - base);
            (4096.0 - x).round().clamp(0.0, 4095.0) as i16
        })
    }

    /// Raw ground values for readings `v`.
    pub fn ground_raw(&self, v: &[f32; 3]) -> [u16; 3] {
        let g = &self.ground;
        std::array::from_fn(|i| {
            (g.black[i] + f64::from(v[i]).clamp(0.0, 1.0) * (g.white[i] - g.black[i])).round() as u16
        })
    }

    /// The raw range a board reports for `range_cm` (the largest raw for ranges ≤ 0).
    pub fn range_raw(&self, range_cm: f32) -> u16 {
        if !(range_cm > 0.0) {
            return u16::MAX;
        }
        let raw = ((f64::from(range_cm) / self.range_and_bearing.k).ln() - RANGE_A) / RANGE_B;
        raw.round().clamp(0.0, f64::from(u16::MAX)) as u16
    }

    /// The raw bearing register pair the board's firmware writes for `bearing_rad`.
    pub fn bearing_raw(bearing_rad: f32) -> u16 {
        ((f64::from(bearing_rad) * 1e4) as i32).clamp(i16::MIN.into(), i16::MAX.into()) as i16 as u16
    }
}

/// `(clamp(x, lo, hi) − lo) / (hi − lo)`.
fn unit(x: f64, lo: f64, hi: f64) -> f32 {
    ((x.clamp(lo, hi) - lo) / (hi - lo)) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calibrated() -> Calibration {
        Calibration {
            proximity: Proximity { base: [100.0; 8], max: [3100.0; 8], disabled: [false; 8] },
            light: Light { base: [96.0; 8], disabled: [false; 8] },
            ground: Ground { black: [300.0; 3], white: [900.0; 3], disabled: [false, false, true] },
            range_and_bearing: RangeAndBearing::default(),
        }
    }

    #[test]
    fn raw_values_map_as_argos3_epuck_maps_them() {
        let c = calibrated();
        // Hardware IR0 (front right) is reading 7; (1600 − 100) / 3000 = 0.5; below base → 0;
        // above max → 1.
        let p = c.proximity(&[1600, 50, 4000, 100, 100, 100, 100, 850]);
        assert_eq!((p[7], p[6], p[5], p[0]), (0.5, 0.0, 1.0, 0.25));
        // Light: x = 4096 − raw; (4096 − 2096 − 96) / 4000 = 0.476.
        let l = c.light(&[2096, 0, 4095, 4096 - 96, 0, 0, 0, 0]);
        assert!((l[7] - 0.476).abs() < 1e-6, "{l:?}");
        assert_eq!((l[6], l[5], l[4]), (1.0, 0.0, 0.0));
        // Ground: (600 − 300) / 600 = 0.5, under black → 0, the disabled right sensor → 0.
        assert_eq!(c.ground(&[600, 200, 900]), [0.5, 0.0, 0.0]);
    }

    #[test]
    fn ranges_and_bearings_follow_the_board() {
        let c = Calibration::default();
        // The worked values of the reference: raw 400 → 78 cm, 600 → 25 cm, 800 → 8 cm.
        assert_eq!(c.range_cm(400).round(), 78.0);
        assert_eq!(c.range_cm(600).round(), 25.0);
        assert_eq!(c.range_cm(800).round(), 8.0);
        for cm in [3.0f32, 10.0, 25.0, 70.0] {
            let back = c.range_cm(c.range_raw(cm));
            assert!((back - cm).abs() / cm < 0.003, "{cm} → {back}");
        }
        // −90° is written −15707 = 0xC2A5 (truncated). Read signed it is −π/2; read unsigned as
        // argos3-epuck does it is 4.9828 rad, normalised to −1.3004 (15.5° off).
        let raw = Calibration::bearing_raw(-std::f32::consts::FRAC_PI_2);
        assert_eq!(raw, 0xC2A5);
        assert!((c.bearing_rad(raw) + std::f32::consts::FRAC_PI_2).abs() < 1e-4);
        let mut reference = c.clone();
        reference.range_and_bearing.bearing = BearingEncoding::Unsigned;
        assert!(
            (reference.bearing_rad(raw) - (0.2704 - std::f32::consts::FRAC_PI_2)).abs() < 1e-3,
            "{}",
            reference.bearing_rad(raw)
        );
        // Positive bearings read the same either way.
        let raw = Calibration::bearing_raw(1.0);
        assert_eq!((c.bearing_rad(raw), reference.bearing_rad(raw)), (1.0, 1.0));
    }

    #[test]
    fn inverses_round_trip_within_a_count() {
        let c = calibrated();
        let v = [0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 0.33];
        let p = c.proximity(&c.proximity_raw(&v));
        let l = c.light(&c.light_raw(&v));
        for j in 0..8 {
            assert!((p[j] - v[j]).abs() <= 0.5 / 3000.0 + 1e-6 && (l[j] - v[j]).abs() <= 0.5 / 4000.0 + 1e-6);
        }
        assert_eq!(c.ground(&c.ground_raw(&[0.0, 0.5, 1.0]))[..2], [0.0, 0.5]);
    }

    #[test]
    fn files_load_with_defaults_for_missing_ones_and_errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("hal-calibration-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("ground.toml"), "black = [300, 310, 320]\nwhite = [900, 910, 920]\n").unwrap();
        std::fs::write(dir.join("range-and-bearing.toml"), "k = 0.09\nbearing = \"unsigned\"\n").unwrap();
        let (c, missing) = Calibration::load(&dir).unwrap();
        assert_eq!(missing, ["proximity.toml", "light.toml"]);
        assert_eq!(c.ground.black, [300.0, 310.0, 320.0]);
        assert_eq!((c.range_and_bearing.k, c.range_and_bearing.packets_per_step), (0.09, 5));
        assert_eq!(c.range_and_bearing.bearing, BearingEncoding::Unsigned);
        std::fs::write(dir.join("ground.toml"), "black = [300, 310, 320]\nwhite = [900, 200, 920]\n").unwrap();
        let e = Calibration::load(&dir).unwrap_err().to_string();
        assert!(e.contains("ground.toml") && e.contains("white[1] = 200 must be greater than black[1] = 310"), "{e}");
        std::fs::write(dir.join("ground.toml"), "black = [300, 310]\nwhite = [900, 910, 920]\n").unwrap();
        let e = Calibration::load(&dir).unwrap_err().to_string();
        assert!(e.contains("ground.toml") && e.contains("black"), "{e}");
        std::fs::write(dir.join("light.toml"), "base = [0, 0, 0, 0, 0, 0, 0, 0]\nbias = 3\n").unwrap();
        let e = Calibration::load(&dir).unwrap_err().to_string();
        assert!(e.contains("light.toml") && e.contains("unknown field `bias`"), "{e}");
        std::fs::write(dir.join("light.toml"), "base = [0, 0\n").unwrap();
        let e = Calibration::load(&dir).unwrap_err().to_string();
        let lines: Vec<&str> = e.lines().collect();
        assert!(lines[0].contains("light.toml") && lines[0].contains("line 1"), "{e}");
        assert!(lines.iter().any(|l| l.ends_with("| base = [0, 0")), "{e}");
        std::fs::remove_file(dir.join("light.toml")).unwrap();
        std::fs::write(dir.join("ground.toml"), "black = [300, 310, 320]\nwhite = [900, 910, 920]\n").unwrap();
        // Found by a hostile-input probe: values no board reports were taken (a k of 1e308 made
        // every range infinite).
        for (file, text, needle) in [
            ("range-and-bearing.toml", "k = 1e308\n", "k = 1e308 must be above 0 and at most 10"),
            (
                "proximity.toml",
                "base = [-9999, 0, 0, 0, 0, 0, 0, 0]\nmax = [9, 9, 9, 9, 9, 9, 9, 9]\n",
                "base[0] = -9999 must be from -4095 to 4095",
            ),
            (
                "proximity.toml",
                "base = [0, 0, 0, 0, 0, 0, 0, 0]\nmax = [99999, 9, 9, 9, 9, 9, 9, 9]\n",
                "max[0] = 99999",
            ),
            ("light.toml", "base = [0, 0, 0, 4096, 0, 0, 0, 0]\n", "base[3] = 4096 must be from 0 to 4095"),
            (
                "ground.toml",
                "black = [300, 310, 320]\nwhite = [900, 70000, 920]\n",
                "white[1] = 70000 must be from 0 to 65535",
            ),
        ] {
            std::fs::write(dir.join(file), text).unwrap();
            let e = Calibration::load(&dir).unwrap_err().to_string();
            assert!(e.contains(file) && e.contains(needle), "{e}");
            std::fs::remove_file(dir.join(file)).unwrap();
        }
        // A base slightly below zero is what a real robot may measure with nothing near.
        let text = "base = [-3, 0, 0, 0, 0, 0, 0, 0]\nmax = [3600, 3600, 3600, 3600, 3600, 3600, 3600, 3600]\n";
        std::fs::write(dir.join("proximity.toml"), text).unwrap();
        assert_eq!(Calibration::load(&dir).unwrap().0.proximity.base[0], -3.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn calibration_files_are_regular_and_small() {
        let dir = std::env::temp_dir().join(format!("hal-calibration-odd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // Found by a hostile-input probe: /dev/zero filled the memory, a FIFO held the robot.
        std::os::unix::fs::symlink("/dev/zero", dir.join("light.toml")).unwrap();
        let e = Calibration::load(&dir).unwrap_err().to_string();
        assert!(e.contains("light.toml") && e.contains("not a regular file"), "{e}");
        std::fs::remove_file(dir.join("light.toml")).unwrap();
        std::fs::write(dir.join("light.toml"), vec![b'#'; 100_000]).unwrap();
        let e = Calibration::load(&dir).unwrap_err().to_string();
        assert!(e.contains("light.toml") && e.contains("longer than 65536 bytes"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
