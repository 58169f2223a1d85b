//! `rps3 reproduce --out DIR`: the paper's case end to end (docs/model.md §8); writes DIR/report.md and
//! one directory per regular run; prints the evidence and the metrics tables. Exit 0 when the
//! report was written.

use super::{eprint, print, ReproduceArgs};
use rps3::report::reproduce::reproduce_into;
use rps3::report::variant_run::metrics_table;
use rps3::Result;
use std::fmt::Write as _;
use std::io::IsTerminal;

/// args => exit code.
pub fn run(args: &ReproduceArgs) -> Result<i32> {
    let tty = std::io::stderr().is_terminal();
    let r = reproduce_into(&super::open_out(&args.out, &args.figures)?, &|stage| {
        if tty {
            eprint(&format!("… {stage}\n"));
        }
    })?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Zhang et al. 2018: the paper's case (θ = 90°) is singular at every sample:"
    );
    for e in &r.evidence {
        let _ = writeln!(
            out,
            "  {:<18} type II: cond ≥ {:.1e}, moment about the leg-line concurrency point {:.2}–{:.2} N·m; \
             constraint rank {}–{} (not 3); reaction system rank {}–{} of 42",
            e.robot,
            e.cond_min,
            e.moment_range.0,
            e.moment_range.1,
            e.constraint_rank.0,
            e.constraint_rank.1,
            e.reaction_rank.0,
            e.reaction_rank.1
        );
    }
    let _ = writeln!(out, "  → no drive forces exist for it; none are printed.\n");
    let _ = writeln!(out, "Regular variants (paper's figures beside ours):\n");
    for run in &r.runs {
        let _ = writeln!(
            out,
            "{} — friction coupling: {}",
            run.robot,
            run.coupling.as_str()
        );
        let _ = writeln!(out, "{}", metrics_table(&run.summary));
    }
    let c = &r.tsai_check;
    let _ = writeln!(
        out,
        "The textbook 3-RPS (tsai-3rps, revolute axes tangent to the base circle): {} of {} samples \
         singular, constraint rank {}–{}, margin ≥ {:.3}; the same friction model:\n",
        c.singular, c.samples, c.constraint_rank.0, c.constraint_rank.1, c.margin.0
    );
    for run in &r.tsai {
        let _ = writeln!(
            out,
            "{} — friction coupling: {}",
            run.robot,
            run.coupling.as_str()
        );
        let _ = writeln!(out, "{}", metrics_table(&run.summary));
    }
    let _ = writeln!(
        out,
        "wrote {0}/report.md and {0}/report.html (links to each run's report.html)",
        args.out.display()
    );
    print(&out)?;
    Ok(0)
}
