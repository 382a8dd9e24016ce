//! The guideway's recorded channels (model-vfife.md §3.6): their names and units, where they sit
//! in a record row, and when each is sampled — so that the passage loop and the scenario's
//! channel list cannot disagree about them.

use std::ops::Range;

use crate::guideway::Guideway;
use crate::units::unit;
use crate::vehicle::ChannelSpec;

/// Per span, in row order: mid-span displacement, mid-span acceleration, start and end rotation.
const PER_SPAN: usize = 4;

/// Records the guideway channels of every span into the first [`GuidewayRecorder::len`] entries
/// of a record row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GuidewayRecorder {
    spans: usize,
}

impl GuidewayRecorder {
    /// The recorder of a guideway of `spans` spans.
    pub fn new(spans: usize) -> Self {
        Self { spans }
    }

    /// Number of guideway channels (the vehicle's follow them in a row).
    pub fn len(&self) -> usize {
        PER_SPAN * self.spans
    }

    /// Whether there are none (no spans).
    pub fn is_empty(&self) -> bool {
        self.spans == 0
    }

    /// The channels in row order: per span `span{k}_mid_disp_m`, `span{k}_mid_accel_m_s2`,
    /// `span{k}_start_rot_rad`, `span{k}_end_rot_rad` (k from 1); the middle span's mid-span
    /// displacement and acceleration are analysed by default.
    pub fn channels(&self) -> Vec<ChannelSpec> {
        let middle = self.spans.div_ceil(2);
        let mut c = Vec::with_capacity(self.len());
        for k in 1..=self.spans {
            let headline = |c: ChannelSpec| {
                if k == middle {
                    c.analysed_by_default()
                } else {
                    c
                }
            };
            c.push(headline(ChannelSpec::new(
                format!("span{k}_mid_disp_m"),
                unit::M,
            )));
            c.push(headline(ChannelSpec::new(
                format!("span{k}_mid_accel_m_s2"),
                unit::M_PER_S2,
            )));
            c.push(ChannelSpec::new(
                format!("span{k}_start_rot_rad"),
                unit::RAD,
            ));
            c.push(ChannelSpec::new(format!("span{k}_end_rot_rad"), unit::RAD));
        }
        c
    }

    /// The row entries of span `k` (0-based).
    pub fn span_entries(&self, k: usize) -> Range<usize> {
        PER_SPAN * k..PER_SPAN * (k + 1)
    }

    /// Samples the state X_n of step n, before the guideway advances: displacements and
    /// rotations.
    pub fn record_state(&self, guideway: &Guideway, row: &mut [f64]) {
        for k in 0..self.spans {
            let r = &mut row[self.span_entries(k)];
            r[0] = guideway.mid_displacement_m(k);
            r[2] = guideway.start_rotation_rad(k);
            r[3] = guideway.end_rotation_rad(k);
        }
    }

    /// The row entry of span `k`'s mid-span acceleration (0-based span). It is not sampled
    /// at its step but filtered from every step's (X_{n+1} − 2X_n + X_{n−1})/Δt² against
    /// aliasing ([`super::antialias`]), so the passage loop fills it.
    pub fn acceleration_entry(&self, k: usize) -> usize {
        self.span_entries(k).start + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_row_layout() {
        let r = GuidewayRecorder::new(3);
        let c = r.channels();
        assert_eq!(c.len(), r.len());
        assert_eq!(c[r.span_entries(1).start].name, "span2_mid_disp_m");
        assert_eq!(c[r.span_entries(2).end - 1].name, "span3_end_rot_rad");
        let defaults: Vec<&str> = c
            .iter()
            .filter(|c| c.role.analysed_by_default)
            .map(|c| c.name.as_str())
            .collect();
        assert_eq!(defaults, ["span2_mid_disp_m", "span2_mid_accel_m_s2"]);
    }
}
