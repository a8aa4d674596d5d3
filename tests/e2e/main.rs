//! End-to-end tests: the real `saltus` binary run in temporary directories.

#![allow(clippy::unwrap_used, reason = "a failing test or benchmark should stop loudly")]

mod batch;
mod chta;
mod docs;
mod faults;
mod geographic;
mod honest;
mod mars;
mod recordings;
mod risk;
mod route;
mod rules;
mod terrain;
mod util;
