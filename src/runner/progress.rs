//! Progress of a run on stderr: indicatif bars (overall bar with rate and ETA, one line per
//! running case) on a terminal outside CI, plain one-line-per-case messages otherwise.

use super::{CaseRecord, Status};
use crate::study::Case;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// Reports case starts and ends.
pub struct Reporter {
    bars: Option<(MultiProgress, ProgressBar)>,
    total: usize,
    finished: AtomicUsize,
}

/// A running case's line.
pub struct Token(Option<ProgressBar>);

/// "path=value, …" for the varied parameters of a case.
pub fn describe(case: &Case) -> String {
    case.varied
        .iter()
        .map(|(p, v)| format!("{p}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

impl Reporter {
    /// A reporter for `total` cases of which `reused` are already complete.
    pub fn new(total: usize, reused: usize, quiet: bool) -> Self {
        let fancy = !quiet && std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
        let bars = fancy.then(|| {
            let mp = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let bar = mp.add(ProgressBar::new(total as u64));
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} cases  {per_sec}  elapsed {elapsed}  ETA {eta}",
                )
                .expect("template"),
            );
            bar.set_position(reused as u64);
            bar.enable_steady_tick(Duration::from_millis(250));
            (mp, bar)
        });
        if bars.is_none() && reused > 0 {
            eprintln!("{reused} of {total} cases already complete: their results are reused");
        }
        Self {
            bars,
            total,
            finished: AtomicUsize::new(reused),
        }
    }

    /// A case starts.
    pub fn start(&self, case: &Case) -> Token {
        match &self.bars {
            Some((mp, _)) => {
                let pb = mp.add(ProgressBar::new_spinner());
                pb.set_message(format!(
                    "case {} {} {}",
                    case.index,
                    case.id,
                    describe(case)
                ));
                pb.enable_steady_tick(Duration::from_millis(200));
                Token(Some(pb))
            }
            None => Token(None),
        }
    }

    /// A case ended with `rec`.
    pub fn finish(&self, token: Token, case: &Case, rec: &CaseRecord) {
        let n = self.finished.fetch_add(1, Ordering::SeqCst) + 1;
        let status = match rec.status {
            Status::Ok => "ok".to_string(),
            _ => format!("FAILED: {}", rec.error.as_deref().unwrap_or("")),
        };
        let line = format!(
            "[{n}/{}] case {} {} {} {:.1} s {status}",
            self.total,
            case.index,
            case.id,
            describe(case),
            rec.wall_time_s
        );
        match (&self.bars, token.0) {
            (Some((mp, bar)), Some(pb)) => {
                pb.finish_and_clear();
                mp.remove(&pb);
                bar.inc(1);
                if rec.status != Status::Ok {
                    let _ = mp.println(line);
                }
            }
            _ => eprintln!("{line}"),
        }
    }

    /// All cases ended.
    pub fn done(&self) {
        if let Some((_, bar)) = &self.bars {
            bar.finish_and_clear();
        }
    }
}
