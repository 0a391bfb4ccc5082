//! The `grasplab` binary as a child process: a command run to its end with a document on stdin, or a
//! long-running one (a server, a worker) watched until it says it is ready and killed when dropped.

use serde_json::Value;
use std::collections::HashMap;
use std::ffi::OsStr;
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::{Arc, LazyLock, Mutex, OnceLock};
use std::time::Duration;

/// A command for the `grasplab` binary built for these tests.
pub(crate) fn grasplab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_grasplab"))
}

/// Runs `grasplab args` in the repository's root with `stdin` as its input, to its end.
pub(crate) fn run(args: &[impl AsRef<OsStr>], stdin: &str) -> Output {
    let mut child = grasplab()
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the grasplab binary runs");
    // Dropped at the end of the statement, so that the command sees the end of its input.
    child.stdin.take().expect("piped stdin").write_all(stdin.as_bytes()).expect("the command reads its input");
    child.wait_with_output().expect("the command ends")
}

/// Runs `grasplab args` on the JSON document `doc`: its exit code (-1 when killed by a signal), its
/// stdout as JSON (`null` when it is not) and its stderr.
pub(crate) fn run_on(args: &[&str], doc: &Value) -> (i32, Value, String) {
    let out = run(args, &doc.to_string());
    let stdout = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (out.status.code().unwrap_or(-1), stdout, String::from_utf8_lossy(&out.stderr).into_owned())
}

/// What a command printed, as [`run_on`] gives it.
type Printed = (i32, Value, String);

/// [`run_on`] for a reference answer that several tests compare with (the command line's result of
/// a deterministic document, trials made by a region): computed once per test process, however many
/// tests and backends ask; a test asking while it is computed waits for it.
pub(crate) fn reference(args: &[&str], doc: &Value) -> Printed {
    static ANSWERS: LazyLock<Mutex<HashMap<String, Arc<OnceLock<Printed>>>>> = LazyLock::new(Mutex::default);
    let key = format!("{args:?} {doc}");
    let answer = ANSWERS.lock().unwrap_or_else(|e| e.into_inner()).entry(key).or_default().clone();
    answer.get_or_init(|| run_on(args, doc)).clone()
}

/// A long-running `grasplab` child process, killed when dropped.
pub(crate) struct Running {
    child: Child,
}

impl Running {
    /// Starts `command` (its stdout discarded) and waits up to 30 s for the first line of its stderr
    /// that `ready` makes something of, which it returns; the panic names `awaited` when none comes.
    pub(crate) fn start<T: Send + 'static>(
        mut command: Command,
        mut ready: impl FnMut(&str) -> Option<T> + Send + 'static,
        awaited: &str,
    ) -> (Running, T) {
        let mut child = command.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().expect("the grasplab binary runs");
        let stderr = child.stderr.take().expect("piped stderr");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut sent = false;
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if !sent {
                    if let Some(found) = ready(&line) {
                        let _ = tx.send(found);
                        sent = true;
                    }
                }
                // Keep draining so that the child never blocks on a full pipe.
            }
        });
        let found = rx.recv_timeout(Duration::from_secs(30)).expect(awaited);
        (Running { child }, found)
    }

    /// The process id.
    pub(crate) fn id(&self) -> u32 {
        self.child.id()
    }

    /// SIGKILL: no chance to clean up or give anything back.
    pub(crate) fn kill(mut self) {
        self.child.kill().expect("the child can be killed");
        let _ = self.child.wait();
    }

    /// SIGTERM, then waits for the exit status.
    pub(crate) fn terminate(mut self) -> ExitStatus {
        Command::new("kill").args(["-TERM", &self.id().to_string()]).status().expect("kill runs");
        self.child.wait().expect("the child exits")
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
