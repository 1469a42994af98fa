//! The `orient` command line; see `orient --help`.
#![deny(unsafe_code)]

mod cli;

fn main() {
    let mut argv = Vec::new();
    for (i, arg) in std::env::args_os().enumerate().skip(1) {
        match arg.into_string() {
            Ok(s) => argv.push(s),
            Err(raw) => {
                eprintln!(
                    "orient: argument {i} is not valid UTF-8: {} (orient takes UTF-8 names and options)",
                    raw.to_string_lossy()
                );
                std::process::exit(2);
            }
        }
    }
    std::process::exit(cli::main(argv));
}
