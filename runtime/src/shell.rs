//! What both command lines (`epuck-runtime` and the designer's `gianduja`) do to behave in a
//! shell pipeline.

/// `... | head` closes our stdout early, and Rust's `println!` then panics. End quietly
/// instead, as command-line tools do (status 141, as if killed by SIGPIPE).
pub fn quiet_on_closed_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}
