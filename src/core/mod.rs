//! The physics, independent of how a sweep is run: numbers ([`real`]), the parameter slots
//! ([`params`]), wing planforms ([`wing`]), the kinematics families ([`kinematics`]), the forces
//! ([`model`]), the output quantities ([`outputs`]), the layout of a sweep row ([`row`]) and one
//! wingbeat's time series ([`trace`]).

pub mod kinematics;
pub mod labels;
pub mod model;
pub mod outputs;
pub mod params;
pub mod real;
pub mod row;
pub mod trace;
pub mod wing;
