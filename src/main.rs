//! The `orient` command line; see `orient --help`.
#![deny(unsafe_code)]

mod cli;

fn main() {
    std::process::exit(cli::main(std::env::args().skip(1).collect()));
}
