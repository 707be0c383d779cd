//! Sweeps over many machines as the README and docs/sweeps.md run them:
//! `scripts/sweep-slurm.sh` on a real single-node Slurm, and the README's GNU parallel
//! one-liner, each on a small grid in parts whose merge must be the unsharded sweep's files
//! but for the wall-clock cells.
//!
//! The Slurm test starts munged, slurmctld and slurmd from Debian's packages, configured in a
//! temporary directory of its own (munge key and socket, ports, state, spool and logs), and
//! stops them by their process ids when it ends, failed or not. Where Slurm cannot start (not
//! root, a program missing, a daemon that does not come up), or GNU parallel is missing, a
//! test prints `skipped: ` and why, and passes; with `REQUIRE_SLURM=1` (as `.ci/run` and the
//! README's test command set it) that is a failure instead.

mod common;

use std::net::TcpListener;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{assert_ok, assert_same_sweep, experiment, sweep};

/// A scene file of four triangles.
const SCENE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\n\
                     f 1 2 3\nf 2 4 3\nf 1 2 5\nf 2 6 5\n";

/// A scene file that cannot be read (a face names a vertex it lacks): the sweep's part that
/// holds its run fails, the other parts do not read it.
const BROKEN_SCENE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";

/// Eleven runs: ten of the Cornell box and one of the scene file (`SCENE_FILE`).
const GRID: &str = r#"
description = "many machines"
render = { width = 16, height = 16, spp = 1, blocks = 2 }
grid = [
    { scenes = ["cornell"], platforms = ["workstation"], compositions = ["2cpu"],
      schedulers = ["work-queue", "gmb"], depths = [2], seeds = [1, 2, 3, 4, 5] },
    { scenes = ["SCENE_FILE"], platforms = ["serial"], schedulers = ["work-queue"],
      depths = [2], seeds = [1] },
]
"#;

/// How long a sweep on the test's Slurm may take before the test gives up.
const JOBS_TIMEOUT: Duration = Duration::from_secs(120);

/// Writes the scene file and the experiment into `dir`; returns the experiment's path.
fn tiny_experiment(dir: &Path) -> String {
    let scene = dir.join("scene.obj");
    std::fs::write(&scene, SCENE).unwrap();
    experiment(
        dir,
        "tiny",
        &GRID.replace("SCENE_FILE", scene.to_str().unwrap()),
    )
}

/// Says why a test cannot run: a skip, or with `REQUIRE_SLURM=1` a failure.
fn skip(why: &str) {
    assert!(
        std::env::var("REQUIRE_SLURM").as_deref() != Ok("1"),
        "REQUIRE_SLURM=1 but {why}"
    );
    eprintln!("skipped: {why} (REQUIRE_SLURM=1 makes this a failure)");
}

/// Finds a program on the PATH or in the system's sbin directories (the daemons' place,
/// not always on a test's PATH).
fn program(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    (std::env::split_paths(&path))
        .chain(["/usr/sbin".into(), "/sbin".into()])
        .map(|dir| dir.join(name))
        .find(|file| file.is_file())
}

fn is_root() -> bool {
    // /proc/self belongs to the process's effective user.
    std::fs::metadata("/proc/self").is_ok_and(|m| m.uid() == 0)
}

/// Returns two TCP ports free at this moment (both held while asked, so not one twice).
fn free_ports() -> [u16; 2] {
    let listeners = [(); 2].map(|()| TcpListener::bind("127.0.0.1:0").unwrap());
    listeners.map(|l| l.local_addr().unwrap().port())
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A single-node Slurm of the test's own: munged, slurmctld and slurmd started in the
/// foreground as the test's children, so that the process ids the test holds are the
/// daemons' own (checked against their pid files). Dropped, it cancels its jobs and stops
/// the daemons.
struct Cluster {
    dir: tempfile::TempDir,
    daemons: Vec<(&'static str, Child)>,
    /// The node's CPUs, as `slurmd -C` counts them.
    cpus: u32,
}

/// The programs the cluster needs: the daemons, the key maker and the clients.
const PROGRAMS: [&str; 9] = [
    "munged",
    "mungekey",
    "slurmctld",
    "slurmd",
    "sbatch",
    "squeue",
    "scontrol",
    "sinfo",
    "scancel",
];

impl Cluster {
    /// Starts the cluster and waits for its node to be idle; returns why it could not.
    fn start() -> Result<Self, String> {
        if !is_root() {
            return Err("not root: the test's Slurm daemons run as root".into());
        }
        if let Some(missing) = PROGRAMS.iter().find(|p| program(p).is_none()) {
            return Err(format!(
                "`{missing}` not found (Debian: apt-get install slurmctld slurmd munge)"
            ));
        }
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        // munged refuses a socket in a directory not every user may enter.
        std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755))
            .map_err(|e| e.to_string())?;
        let mut cluster = Self {
            dir,
            daemons: Vec::new(),
            cpus: 0,
        };
        cluster.start_munge()?;
        cluster.configure()?;
        cluster.spawn("slurmctld", &["-D"])?;
        cluster.spawn("slurmd", &["-D"])?;
        cluster.wait_for_idle_node()?;
        cluster.check_pid_files()?;
        Ok(cluster)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// Runs `program` against this cluster: `SLURM_CONF` names its configuration, and no
    /// Slurm variable of a job the test itself might run in gets through.
    fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut command = Command::new(program);
        for (name, _) in std::env::vars_os() {
            let name = name.to_string_lossy();
            if name.starts_with("SLURM_") || name.starts_with("SBATCH_") {
                command.env_remove(&*name);
            }
        }
        command.env("SLURM_CONF", self.path("slurm.conf"));
        command
    }

    /// Runs one of the [`PROGRAMS`] to its end and returns what it printed; a failure is an
    /// error.
    fn client(&self, name: &str, args: &[&str]) -> Result<String, String> {
        let mut command = self.command(program(name).expect("checked"));
        let output = (command.args(args).output()).map_err(|e| format!("{name}: {e}"))?;
        if !output.status.success() {
            return Err(format!("{name} {args:?}: {}", text(&output.stderr)));
        }
        Ok(text(&output.stdout))
    }

    /// Starts a daemon in the foreground, its output in `<name>.log`.
    fn spawn(&mut self, name: &'static str, args: &[&str]) -> Result<(), String> {
        let log =
            std::fs::File::create(self.path(&format!("{name}.log"))).map_err(|e| e.to_string())?;
        let child = (self.command(program(name).expect("checked")).args(args))
            .stdin(Stdio::null())
            .stdout(log.try_clone().map_err(|e| e.to_string())?)
            .stderr(log)
            .spawn()
            .map_err(|e| format!("{name}: {e}"))?;
        self.daemons.push((name, child));
        Ok(())
    }

    /// Starts munged with a key, socket, pid and seed file of its own.
    fn start_munge(&mut self) -> Result<(), String> {
        let key = self.path("munge.key");
        let created = (Command::new(program("mungekey").expect("checked")))
            .args(["--create", "--keyfile"])
            .arg(&key)
            .output()
            .map_err(|e| e.to_string())?;
        if !created.status.success() {
            return Err(format!("mungekey: {}", text(&created.stderr)));
        }
        let option = |name: &str, file: &str| format!("--{name}={}", self.path(file).display());
        let args = [
            "-F".to_owned(),
            option("socket", "munge.socket"),
            option("key-file", "munge.key"),
            option("pid-file", "munged.pid"),
            option("seed-file", "munged.seed"),
        ];
        self.spawn("munged", &args.each_ref().map(String::as_str))?;
        let socket = self.path("munge.socket");
        self.wait(Duration::from_secs(10), "munged's socket", || {
            Ok(socket.exists())
        })
    }

    /// Writes `slurm.conf`: one node, this machine's CPUs, everything in the temporary
    /// directory, no accounting, processes tracked without cgroups, and jobs scheduled as soon
    /// as they are submitted or free a CPU (by default up to 3 s later: a test of three waves
    /// of jobs would wait for that most of its time).
    fn configure(&mut self) -> Result<(), String> {
        // `slurmd -C` prints this machine as a node line: its name and CPU layout (its memory,
        // which the node would be drained for if it shrank, is left out).
        let node = self.client("slurmd", &["-C"])?;
        let node: Vec<&str> = (node.lines().next().unwrap_or_default())
            .split_whitespace()
            .filter(|field| !field.starts_with("RealMemory="))
            .collect();
        let value = |key: &str| node.iter().find_map(|f| f.strip_prefix(key));
        let name = value("NodeName=").ok_or("slurmd -C names no node")?;
        self.cpus = (value("CPUs=").and_then(|c| c.parse().ok())).ok_or("slurmd -C: no CPUs")?;
        let path = |file: &str| self.path(file).display().to_string();
        let ports = free_ports();
        let conf = format!(
            "ClusterName=harness-test\n\
             SlurmctldHost={name}(127.0.0.1)\n\
             SlurmctldPort={}\n\
             SlurmdPort={}\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             AuthType=auth/munge\n\
             CredType=cred/munge\n\
             AuthInfo=socket={}\n\
             StateSaveLocation={}\n\
             SlurmdSpoolDir={}\n\
             SlurmctldPidFile={}\n\
             SlurmdPidFile={}\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             SchedulerParameters=batch_sched_delay=0\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\n\
             MpiDefault=none\n\
             MailProg=/bin/true\n\
             ReturnToService=2\n\
             {} NodeAddr=127.0.0.1 State=UNKNOWN\n\
             PartitionName=test Nodes={name} Default=YES MaxTime=INFINITE State=UP\n",
            ports[0],
            ports[1],
            path("munge.socket"),
            path("state"),
            path("spool"),
            path("slurmctld.pid"),
            path("slurmd.pid"),
            node.join(" "),
        );
        std::fs::write(self.path("slurm.conf"), conf).map_err(|e| e.to_string())
    }

    fn wait_for_idle_node(&self) -> Result<(), String> {
        self.wait(Duration::from_secs(30), "an idle node", || {
            Ok(self.client("sinfo", &["-h", "-o", "%t"])?.trim() == "idle")
        })
    }

    /// Checks that each daemon's pid file holds the process id the test will stop it by.
    fn check_pid_files(&self) -> Result<(), String> {
        for (name, daemon) in &self.daemons {
            let written = std::fs::read_to_string(self.path(&format!("{name}.pid")));
            let written = written.map_err(|e| format!("{name}.pid: {e}"))?;
            if written.trim() != daemon.id().to_string() {
                return Err(format!("{name}.pid holds {written}, not {}", daemon.id()));
            }
        }
        Ok(())
    }

    /// Polls `done` until it holds; an error after `timeout`, with the daemons' logs.
    fn wait(
        &self,
        timeout: Duration,
        what: &str,
        mut done: impl FnMut() -> Result<bool, String>,
    ) -> Result<(), String> {
        let start = Instant::now();
        let mut last = Ok(false);
        while start.elapsed() < timeout {
            last = done();
            if matches!(last, Ok(true)) {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        Err(format!(
            "no {what} after {timeout:?} (last: {last:?}); {}",
            self.logs()
        ))
    }

    /// Returns the end of each daemon's log.
    fn logs(&self) -> String {
        let tail = |name: &str| {
            let log = std::fs::read_to_string(self.path(&format!("{name}.log")));
            let log = log.unwrap_or_default();
            let lines: Vec<&str> = log.lines().collect();
            lines[lines.len().saturating_sub(15)..].join("\n")
        };
        (self.daemons.iter())
            .map(|(name, _)| format!("\n--- {name}.log:\n{}", tail(name)))
            .collect()
    }

    /// Says whether no job is pending or running.
    fn queue_empty(&self) -> Result<bool, String> {
        Ok(self.client("squeue", &["-h"])?.trim().is_empty())
    }

    /// Waits until no job is pending or running.
    fn wait_for_jobs(&self) {
        if let Err(e) = self.wait(JOBS_TIMEOUT, "end of the jobs", || self.queue_empty()) {
            panic!("{e}\n--- squeue: {:?}", self.client("squeue", &[]));
        }
    }

    /// Returns each job's (or array task's) `scontrol` fields: state, reason, array task.
    fn jobs(&self, id: &str) -> Vec<Job> {
        let shown = self.client("scontrol", &["-o", "show", "job", id]).unwrap();
        shown.lines().map(Job::parse).collect()
    }
}

impl Drop for Cluster {
    /// Cancels the jobs left (a failed test's), then stops each daemon by its process id,
    /// the last started first.
    fn drop(&mut self) {
        // Jobs run only once slurmd is up; without it scancel would wait for the controller.
        let slurmd = self.daemons.iter().any(|(name, _)| *name == "slurmd");
        if slurmd && self.client("scancel", &["--user=root"]).is_ok() {
            let ended = || self.queue_empty();
            let _ = self.wait(Duration::from_secs(10), "end of the cancelled jobs", ended);
        }
        while let Some((name, mut daemon)) = self.daemons.pop() {
            if let Err(e) = daemon.kill().and_then(|()| daemon.wait().map(drop)) {
                eprintln!("stopping {name} (pid {}): {e}", daemon.id());
            }
        }
    }
}

/// A job's or an array task's state, as `scontrol -o show job` prints it.
#[derive(Debug)]
struct Job {
    state: String,
    reason: String,
    /// The array task's id (its part), none for a job outside an array.
    task: Option<u32>,
}

impl Job {
    fn parse(line: &str) -> Self {
        let field = |key: &str| {
            (line.split_whitespace())
                .find_map(|f| f.strip_prefix(key))
                .unwrap_or_default()
                .to_owned()
        };
        Self {
            state: field("JobState="),
            reason: field("Reason="),
            task: field("ArrayTaskId=").parse().ok(),
        }
    }
}

/// A sweep submitted by the script: its array's and its merge's job ids.
struct Submitted {
    array: String,
    merge: String,
}

/// Runs `scripts/sweep-slurm.sh` as a user would, in `dir`: `args` after the experiment and
/// output, `options` as `$SBATCH_OPTIONS` (none: the shipped script as it is).
fn sweep_slurm(cluster: &Cluster, dir: &Path, args: &[&str], options: Option<&str>) -> Output {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../scripts/sweep-slurm.sh");
    let mut command = cluster.command("bash");
    command.arg(script).args(args).current_dir(dir);
    command.env("HARNESS", env!("CARGO_BIN_EXE_harness"));
    if let Some(options) = options {
        command.env("SBATCH_OPTIONS", options);
    }
    command.output().unwrap()
}

/// Submits the sweep of `experiment` into `out` in three parts and returns its jobs.
fn submit(cluster: &Cluster, dir: &Path, experiment: &str, out: &Path) -> Submitted {
    let out = out.to_str().unwrap();
    let output = sweep_slurm(cluster, dir, &[experiment, out, "3"], None);
    assert_ok(&output);
    let stdout = text(&output.stdout);
    // "submitted parts 1-3 of 3 as job array A and their merge as job M"
    let words: Vec<&str> = stdout
        .lines()
        .next()
        .unwrap_or_default()
        .split_whitespace()
        .collect();
    let array = words.iter().position(|w| *w == "array").expect(&stdout);
    Submitted {
        array: words[array + 1].to_owned(),
        merge: words.last().expect(&stdout).to_string(),
    }
}

/// Returns the states of the array's tasks, by part.
fn parts(cluster: &Cluster, array: &str) -> Vec<(u32, String)> {
    let mut tasks: Vec<(u32, String)> = (cluster.jobs(array).into_iter())
        .map(|job| (job.task.expect("an array task"), job.state))
        .collect();
    tasks.sort();
    tasks
}

/// Asserts that a request for more cores a task than the node has is refused, naming the
/// option, before anything is submitted.
fn assert_too_many_cores_refused(cluster: &Cluster, dir: &Path, experiment: &str) {
    let too_many = format!("--cpus-per-task={}", cluster.cpus + 1);
    let args = [experiment, "never", "3"];
    let refused = sweep_slurm(cluster, dir, &args, Some(&too_many));
    let message = text(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{message}");
    for needle in [
        "nothing was submitted",
        "SBATCH_OPTIONS=\"--cpus-per-task=C\"",
    ] {
        assert!(message.contains(needle), "`{needle}` not in:\n{message}");
    }
    assert_eq!(cluster.queue_empty(), Ok(true), "nothing submitted");
}

/// Sweeps in three parts with the shipped script, no options, and asserts that the parts and
/// then their merge ran.
fn sweep_on_slurm(cluster: &Cluster, dir: &Path, experiment: &str, out: &Path) {
    let jobs = submit(cluster, dir, experiment, out);
    cluster.wait_for_jobs();
    let completed = |k| (k, "COMPLETED".to_owned());
    assert_eq!(
        parts(cluster, &jobs.array),
        (1..=3).map(completed).collect::<Vec<_>>()
    );
    assert_eq!(cluster.jobs(&jobs.merge)[0].state, "COMPLETED");
}

/// Sweeps an experiment that fails one part; asserts that the merge job was cancelled
/// unstarted and that the part's output says so. Returns the command it names to rerun
/// the part and merge.
fn sweep_failing_a_part(cluster: &Cluster, dir: &Path, experiment: &str, out: &Path) -> String {
    let jobs = submit(cluster, dir, experiment, out);
    cluster.wait_for_jobs();
    let failed: Vec<u32> = (parts(cluster, &jobs.array).into_iter())
        .filter_map(|(k, state)| (state == "FAILED").then_some(k))
        .collect();
    assert_eq!(failed.len(), 1, "one part fails{}", cluster.logs());
    let merge = &cluster.jobs(&jobs.merge)[0];
    assert_eq!(
        (merge.state.as_str(), merge.reason.as_str()),
        ("CANCELLED", "DependencyNeverSatisfied")
    );
    let merge_output = dir.join(format!("harness-merge-{}.out", jobs.merge));
    assert!(!merge_output.exists(), "the merge job never started");
    assert!(!out.join("tiny.csv").exists(), "nothing merged");

    let k = failed[0];
    let output = dir.join(format!("harness-sweep-{}_{k}.out", jobs.array));
    let output = std::fs::read_to_string(output).unwrap();
    assert!(
        output.contains(&format!("part {k} of 3 failed")),
        "{output}"
    );
    let rerun = (output.lines().map(str::trim)).find(|line| line.starts_with("HARNESS="));
    let rerun = rerun.unwrap_or_else(|| panic!("no rerun command in:\n{output}"));
    assert!(rerun.ends_with(&format!(" 3 {k}")), "{rerun}");
    rerun.to_owned()
}

#[test]
fn the_slurm_script_sweeps_in_parts_merges_and_holds_the_merge_of_a_failed_part() {
    let cluster = match Cluster::start() {
        Ok(cluster) => cluster,
        Err(why) => return skip(&format!("Slurm cannot start here: {why}")),
    };
    let dir = cluster.path("work");
    std::fs::create_dir(&dir).unwrap();
    let experiment = tiny_experiment(&dir);
    let whole = dir.join("whole");
    assert_ok(&sweep(&experiment, &whole, &[]));

    assert_too_many_cores_refused(&cluster, &dir, &experiment);
    let merged = dir.join("merged");
    sweep_on_slurm(&cluster, &dir, &experiment, &merged);
    assert_same_sweep(&whole, &merged);

    // The scene file broken, one part fails; fixed, the command its output names reruns it
    // and merges.
    let scene = dir.join("scene.obj");
    std::fs::write(&scene, BROKEN_SCENE).unwrap();
    let failed = dir.join("failed");
    let rerun = sweep_failing_a_part(&cluster, &dir, &experiment, &failed);
    std::fs::write(&scene, SCENE).unwrap();
    let mut command = cluster.command("bash");
    let output = command.args(["-c", &rerun]).current_dir(&dir).output();
    assert_ok(&output.unwrap());
    cluster.wait_for_jobs();
    assert_same_sweep(&whole, &failed);
}

/// Returns the README's GNU parallel one-liner, as a user would copy it.
fn readme_one_liner() -> String {
    let readme = include_str!("../../README.md");
    let line = readme
        .lines()
        .find(|l| l.starts_with("parallel harness sweep "));
    line.expect("the README's GNU parallel line").to_owned()
}

#[test]
fn the_readme_gnu_parallel_one_liner_merges_into_the_unsharded_sweep() {
    if program("parallel").is_none() {
        return skip("GNU parallel not found (Debian: apt-get install parallel)");
    }
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let experiment = tiny_experiment(dir);
    let whole = dir.join("whole");
    assert_ok(&sweep(&experiment, &whole, &[]));

    // `harness` on the PATH, as the line has it; EXPERIMENT filled in.
    let bin = Path::new(env!("CARGO_BIN_EXE_harness")).parent().unwrap();
    let path = std::env::join_paths(
        std::iter::once(bin.to_path_buf())
            .chain(std::env::split_paths(&std::env::var_os("PATH").unwrap())),
    );
    let line = readme_one_liner().replace("EXPERIMENT", &experiment);
    let output = (Command::new("bash").args(["-c", &line]))
        .current_dir(dir)
        .env("PATH", path.unwrap())
        .output()
        .unwrap();
    assert_ok(&output);
    assert_same_sweep(&whole, &dir.join("results"));
}
