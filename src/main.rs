//! The `grasplab` binary: everything lives in the library.

fn main() -> std::process::ExitCode {
    grasplab::cli::main()
}
