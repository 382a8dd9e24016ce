//! Vehicle–guideway coupling: the passage runner (model-vfife.md §3.6–3.7) and the modes of the
//! frozen linearised system (§5).

pub mod antialias;
pub mod irregularity;
pub mod modes;
pub mod passage;
pub mod recorder;
pub mod stats;

pub use irregularity::{GuidewayIrregularity, Smooth};
pub use modes::{FrozenMode, FrozenModeKind, FrozenModes, frozen_car_modes};
pub use passage::{
    PassageConfig, PassageResult, Timeline, choose_time_step_s, run_passage, run_passage_recording,
    time_step_dividing_s,
};
pub use recorder::GuidewayRecorder;
pub use stats::ChannelSummary;

#[cfg(test)]
mod validation_tests;
