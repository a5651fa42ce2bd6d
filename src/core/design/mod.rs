//! The paper's aircraft models and control-law syntheses, built on [`super::lti`]: models and
//! their files, the open-loop analysis, the classical and model-following designs, the
//! analytical approximations, the pipeline that runs them, the design-space maps, and the
//! design requirements checked on the closed loops.
pub mod analytic;
pub mod classical;
pub mod delay;
pub mod inputs;
pub mod map;
pub mod model;
pub mod model_following;
pub mod pipeline;
pub mod plant;
pub mod requirements;
pub mod symmetric_locus;
