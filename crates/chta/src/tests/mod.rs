//! The analysis against hand values, direct simulation, brute force and the independent
//! checker, with the graph benchmark: in the crate, for they reach the hop solver and the hop
//! graph, which are not public.

mod bench;
mod closed_forms;
mod honest;
mod plans;
mod risk;
mod support;
