//! End-to-end tests: the real `saltus` binary run in temporary directories.

mod chta;
mod util;
