//! `spark-server`: placeholder until the soccer crate lands.
fn main() {}
