//! `rps3` binary: parses the command line ([`cli::run`]), prints `error: <message>` on stderr
//! for a failure and exits with its code (docs/interface.md: 0 ok, 2 usage, 3 input file,
//! 4 infeasible, 1 output).

mod cli;

fn main() {
    let code = match cli::run() {
        Ok(code) => code,
        Err(e) => {
            cli::eprint(&format!("error: {e}\n"));
            e.exit_code()
        }
    };
    std::process::exit(code);
}
