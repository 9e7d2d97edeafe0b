//! The `exolink` command: the desktop app (with no arguments) and headless subcommands.

mod cli;

fn main() -> std::process::ExitCode {
    quiet_on_broken_pipe();
    match cli::run(cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // One line per cause, no backtrace: these are users' errors, not ours.
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}

/// `exolink types | head`: when the reader of standard output goes away, stop quietly
/// with the status a shell reports for SIGPIPE (128 + 13), as other Unix tools do,
/// instead of panicking in `println!`. Every other panic keeps the default report.
fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info.payload_as_str().unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}
