//! The `gianduja` command line.

fn main() -> std::process::ExitCode {
    runtime::shell::quiet_on_closed_pipe();
    designer::cli::main()
}
