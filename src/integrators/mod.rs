//! Time integration: the predictor-corrector scheme of Eqs. 21-23 ([`predictor_corrector`]) and
//! the adaptive time step of Eqs. 24-25 plus the viscous-diffusion limit ([`timestep`]).

pub mod predictor_corrector;
pub mod timestep;
