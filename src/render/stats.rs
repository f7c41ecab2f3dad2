//! What a render did: rays by kind, and time per phase (`ronray render --stats`).

use serde::Serialize;
use std::ops::AddAssign;

/// Rays cast, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct RayCounts {
    /// Camera rays.
    pub primary: u64,
    /// Camera rays that hit something.
    pub primary_hits: u64,
    /// Shadow rays (one per hit and light in front of the surface, for shaders that use
    /// light).
    pub shadow: u64,
    /// Shadow rays that found a blocker.
    pub shadow_blocked: u64,
    /// Reflection rays (mirrors, and glass's reflected part).
    pub reflection: u64,
    /// Refraction rays (glass's transmitted part).
    pub refraction: u64,
}

impl RayCounts {
    /// Every ray cast: primary, shadow, reflection and refraction.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.primary + self.shadow + self.reflection + self.refraction
    }
}

impl AddAssign for RayCounts {
    fn add_assign(&mut self, o: RayCounts) {
        self.primary += o.primary;
        self.primary_hits += o.primary_hits;
        self.shadow += o.shadow;
        self.shadow_blocked += o.shadow_blocked;
        self.reflection += o.reflection;
        self.refraction += o.refraction;
    }
}

/// Seconds spent in each phase of `ronray render`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PhaseTimes {
    /// Reading and checking the scene and its OBJ files.
    pub load_s: f64,
    /// Building the BVHs.
    pub build_s: f64,
    /// Tracing (and, for a PNG file, compressing the rows as they are finished:
    /// [`super::png_stream`]).
    pub render_s: f64,
    /// Encoding (what is left of it) and writing the image.
    pub write_s: f64,
}

/// The process's peak resident memory so far, in bytes (Linux: `VmHWM` of
/// `/proc/self/status`; `None` elsewhere).
#[must_use]
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
