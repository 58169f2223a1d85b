//! `rps3 reproduce` (INTERFACE.md). Placeholder until its owner builds it.

/// Runs `rps3 reproduce`: args => exit code. Not built yet: always an infeasible-request error.
pub fn run(args: &super::ReproduceArgs) -> rps3::Result<i32> {
    let _ = args;
    Err(rps3::Error::Infeasible(
        "`rps3 reproduce` is not built yet".into(),
    ))
}
