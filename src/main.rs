//! The `bragg` binary: see `bragg --help`.

fn main() -> std::process::ExitCode {
    bragg_cli::main()
}
