//! `miro-rl`: see the library, `miro_rl_cli`, for everything it does.

fn main() -> std::process::ExitCode {
    miro_rl_cli::run(std::env::args_os())
}
