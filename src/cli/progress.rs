//! Progress on standard error: a bar on a terminal, and one plain line per step where standard
//! error is a file (a long run in the background logs how far it has got).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle, TermLike};
use std::io::{self, IsTerminal, Write};
use std::sync::Mutex;
use std::time::Instant;

/// Seconds before a log gets its first line of progress.
const LOG_AFTER_S: f64 = 5.0;

/// A bar of `len` steps: with rate and ETA on a terminal, a line per step in a log.
pub fn bar(len: usize, message: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    if io::stderr().is_terminal() {
        bar.set_style(
            ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {per_sec} ETA {eta}")
                .expect("the template is valid")
                .progress_chars("=> "),
        );
    } else {
        bar.set_style(
            ProgressStyle::with_template("{msg} {pos}/{len}").expect("the template is valid"),
        );
        bar.set_draw_target(ProgressDrawTarget::term_like(Box::new(LogLines::new(
            io::stderr(),
        ))));
    }
    bar.set_message(message.to_string());
    bar
}

/// A "terminal" that writes each new state of a bar as a line, with the seconds since it began:
/// not its first state, nothing while the state stays the same, and nothing in the first
/// [`LOG_AFTER_S`] (a short run, or one refused at its first input, says only what it has to).
struct LogLines<W> {
    start: Instant,
    /// The writer and the last line written.
    out: Mutex<(W, String)>,
}

impl<W: Write> LogLines<W> {
    fn new(out: W) -> Self {
        Self {
            start: Instant::now(),
            out: Mutex::new((out, String::new())),
        }
    }
}

impl<W> std::fmt::Debug for LogLines<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LogLines")
    }
}

impl<W: Write + Send> TermLike for LogLines<W> {
    fn width(&self) -> u16 {
        200
    }
    fn move_cursor_up(&self, _: usize) -> io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> io::Result<()> {
        self.write_str(s)
    }
    fn write_str(&self, s: &str) -> io::Result<()> {
        let line = s.trim();
        let mut guard = self.out.lock().unwrap_or_else(|e| e.into_inner());
        let (out, last) = &mut *guard;
        if line.is_empty() || line == last.as_str() {
            return Ok(());
        }
        let first = last.is_empty();
        *last = line.to_string();
        let elapsed = self.start.elapsed().as_secs_f64();
        if first || elapsed < LOG_AFTER_S {
            return Ok(());
        }
        writeln!(out, "{line} ({elapsed:.0} s)")
    }
    fn clear_line(&self) -> io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> io::Result<()> {
        self.out.lock().unwrap_or_else(|e| e.into_inner()).0.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_run_logs_one_line_per_step_and_a_short_one_nothing() {
        let steps = [
            "packings 0/3",
            "packings 1/3",
            "packings 1/3",
            "",
            "packings 3/3",
        ];
        let mut log = LogLines::new(Vec::new());
        for s in steps {
            log.write_str(s).unwrap();
        }
        assert!(
            log.out.get_mut().unwrap().0.is_empty(),
            "a short run logs nothing"
        );
        log.start -= std::time::Duration::from_secs_f64(LOG_AFTER_S);
        for s in steps {
            log.write_str(s).unwrap();
        }
        let text = String::from_utf8(log.out.into_inner().unwrap().0).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        assert!(lines[0].starts_with("packings 0/3 ("), "{text}");
        assert!(lines[2].starts_with("packings 3/3 ("), "{text}");
    }
}
