//! The `gianduja` command line.

fn main() -> std::process::ExitCode {
    designer::cli::main()
}
