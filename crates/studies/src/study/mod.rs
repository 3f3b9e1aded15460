//! The study seam: what a workability test built on the engine is, and the one registry that
//! the case reader ([`crate::case_file`]), the runner ([`crate::runs`]) and the command line
//! read.
//!
//! A study ([`Study`]) owns one top-level section of a case file (`[lflow]`, `[flow_table]`)
//! and says, for a case that gives it:
//! - its keys ([`Study::Config`], refusing unknown keys) and their checks ([`Study::check`],
//!   typed [`ParamError`]s);
//! - the geometry it expands into the case the engine runs ([`Study::expand`]) and how the
//!   engine measures the flow there ([`Study::flow`]);
//! - the measurement columns it adds to `timeseries.csv` ([`Study::columns`], whose last
//!   values `summary.json` holds as `final_<name>`);
//! - its stop rule, an observer of the run ([`Study::stop_rule`]), and that rule in words;
//! - the lines `rheosph run` prints about its result ([`Study::ending`], [`Study::outcome`]);
//! - optionally a subcommand of its own, with its flags, that runs its set of cases and writes
//!   its report ([`Study::command`], [`Study::run_command`]); the set of cases runs on the one
//!   job queue ([`queue::run_jobs`]).
//!
//! A study is one folder implementing [`Study`] on a unit struct, and one line in
//! [`crate::SHIPPED_STUDIES`] (beside its `pub mod` line in `lib.rs`). A registry that a test or an
//! example builds ([`Registry::with`]) reads, runs and checks case files with its studies in
//! the same way.

pub mod queue;
#[cfg(test)]
mod tests;

use rheosph_engine::case::{parse_toml, Case, CaseError};
use rheosph_engine::measure::FlowMeasure;
pub use rheosph_engine::model::rheology::ParamError;
use rheosph_engine::run::{RunObserver, RunSummary, StudyColumns};
use std::any::Any;
use std::collections::BTreeMap;
use std::fmt::Debug;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;

/// What the program gives a study's own subcommand besides its flags: the global flags.
#[derive(Clone, Copy, Debug, Default)]
pub struct CommandContext {
    /// `--quiet`.
    pub quiet: bool,
    /// `--threads N`.
    pub threads: Option<usize>,
}

/// One workability test on the engine (see the module docs). Implemented on a unit struct;
/// every method but the section's keys, its checks and its geometry has a default that adds
/// nothing.
pub trait Study: Copy + Debug + Send + Sync + 'static {
    /// The keys of the study's section, refusing unknown keys (`#[serde(deny_unknown_fields)]`),
    /// every key with its default.
    type Config: serde::Serialize
        + serde::de::DeserializeOwned
        + Clone
        + Debug
        + PartialEq
        + Send
        + Sync
        + 'static;

    /// The case-file section (a top-level table name), e.g. `"lflow"`.
    const SECTION: &'static str;

    /// Whether `summary.json`'s `case` (and a checkpoint's stored case) carries the section as
    /// `null` when the case file has none. The L-flow's does: every run's case has an
    /// `lflow` key.
    const NULL_WHEN_ABSENT: bool = false;

    /// Whether, when the section's own checks fail, the engine's problems of the expanded case
    /// are reported with them (true where the geometry expands whatever the keys are).
    const ENGINE_PROBLEMS_TOO: bool = false;

    /// The problems of the section's keys, against the case they are in (`dx_m`, gravity,
    /// dimension): each names its key (`lflow.fill_height_m`), its value and what is allowed.
    fn check(&self, config: &Self::Config, case: &Case) -> Vec<ParamError>;

    /// The case the engine runs: the study's fluid and walls put into `case`.
    fn expand(&self, config: &Self::Config, case: &Case) -> Case;

    /// How the engine measures `flow_distance_m` and the flow stop (default: from the initial
    /// front along the case's `flow_axis`).
    fn flow(&self, _config: &Self::Config, _case: &Case) -> FlowMeasure {
        FlowMeasure::default()
    }

    /// The columns the study adds to `timeseries.csv` at every output (None: none).
    fn columns(&self, _config: &Self::Config, _case: &Case) -> Option<Arc<dyn StudyColumns>> {
        None
    }

    /// The stop rule installed beside the run (None: the run goes to its end time).
    fn stop_rule(&self, _config: &Self::Config, _case: &Case) -> Option<Box<dyn RunObserver>> {
        None
    }

    /// The stop rule in words, for `rheosph check` and the progress bar, when it may end the
    /// run before its end time, e.g. "ends at flow stop or at the end wall".
    fn stop_rule_words(&self, _config: &Self::Config, _case: &Case) -> Option<String> {
        None
    }

    /// What `rheosph run` adds to "end time T s reached" for a run that ran to its end time
    /// (e.g. whether the flow stopped), starting with "; ".
    fn ending(&self, _config: &Self::Config, _summary: &RunSummary) -> Option<String> {
        None
    }

    /// What came out, in words, for `rheosph run`'s `result:` line (None: the engine's front
    /// and largest speed).
    fn outcome(&self, _config: &Self::Config, _summary: &RunSummary) -> Option<String> {
        None
    }

    /// The study's own subcommand with its flags (None: it has none). The program adds the
    /// global flags (`--quiet`, `--threads`).
    fn command(&self) -> Option<clap::Command> {
        None
    }

    /// Runs the study's subcommand with the flags given ([`Study::command`]); the exit status.
    fn run_command(&self, _args: &clap::ArgMatches, _ctx: CommandContext) -> ExitCode {
        ExitCode::FAILURE
    }
}

/// A study behind a pointer: what the registry holds. Implemented for every [`Study`].
pub trait AnyStudy: Send + Sync {
    /// [`Study::SECTION`].
    fn section(&self) -> &'static str;
    /// [`Study::NULL_WHEN_ABSENT`].
    fn null_when_absent(&self) -> bool;
    /// Parses the section out of the studies' copy of a case file (see [`crate::case_file`]):
    /// None when the text does not give it. Messages carry the file's line numbers.
    fn read(&self, text: &str, file: &Path) -> Result<Option<Box<dyn Section>>, CaseError>;
    /// The section back from its JSON ([`Section::to_json`]); None for `null` or absent.
    /// (`&self` is the study that reads it: a method of the registry's entry, not a
    /// constructor.)
    #[allow(clippy::wrong_self_convention)]
    fn from_json(&self, value: serde_json::Value) -> Result<Option<Box<dyn Section>>, String>;
    /// [`Study::command`].
    fn command(&self) -> Option<clap::Command>;
    /// [`Study::run_command`].
    fn run_command(&self, args: &clap::ArgMatches, ctx: CommandContext) -> ExitCode;
}

impl<S: Study> AnyStudy for S {
    fn section(&self) -> &'static str {
        S::SECTION
    }
    fn null_when_absent(&self) -> bool {
        S::NULL_WHEN_ABSENT
    }
    fn read(&self, text: &str, file: &Path) -> Result<Option<Box<dyn Section>>, CaseError> {
        let mut map = parse_toml::<BTreeMap<String, S::Config>>(text, file)?;
        Ok(map.remove(S::SECTION).map(|config| {
            Box::new(Given {
                study: *self,
                config,
            }) as Box<dyn Section>
        }))
    }
    fn from_json(&self, value: serde_json::Value) -> Result<Option<Box<dyn Section>>, String> {
        let config: Option<S::Config> = serde_json::from_value(value).map_err(|e| e.to_string())?;
        Ok(config.map(|config| {
            Box::new(Given {
                study: *self,
                config,
            }) as Box<dyn Section>
        }))
    }
    fn command(&self) -> Option<clap::Command> {
        Study::command(self)
    }
    fn run_command(&self, args: &clap::ArgMatches, ctx: CommandContext) -> ExitCode {
        Study::run_command(self, args, ctx)
    }
}

/// A study section as a case file gives it: the study and its keys. Implemented by
/// [`Given`]; the case reader and the runner hold sections as `Box<dyn Section>`.
pub trait Section: Debug + Send + Sync {
    /// The section name.
    fn section(&self) -> &'static str;
    /// [`Study::check`].
    fn check(&self, case: &Case) -> Vec<ParamError>;
    /// [`Study::ENGINE_PROBLEMS_TOO`].
    fn engine_problems_too(&self) -> bool;
    /// [`Study::expand`].
    fn expand(&self, case: &Case) -> Case;
    /// [`Study::flow`].
    fn flow(&self, case: &Case) -> FlowMeasure;
    /// [`Study::columns`].
    fn columns(&self, case: &Case) -> Option<Arc<dyn StudyColumns>>;
    /// [`Study::stop_rule`].
    fn stop_rule(&self, case: &Case) -> Option<Box<dyn RunObserver>>;
    /// [`Study::stop_rule_words`].
    fn stop_rule_words(&self, case: &Case) -> Option<String>;
    /// [`Study::ending`].
    fn ending(&self, summary: &RunSummary) -> Option<String>;
    /// [`Study::outcome`].
    fn outcome(&self, summary: &RunSummary) -> Option<String>;
    /// The keys as JSON (the case as given).
    fn to_json(&self) -> serde_json::Value;
    /// The keys, for [`StudySections::get`].
    fn config(&self) -> &dyn Any;
    /// The keys, for [`StudySections::get_mut`].
    fn config_mut(&mut self) -> &mut dyn Any;
    /// A copy.
    fn clone_box(&self) -> Box<dyn Section>;
    /// Same study, same keys.
    fn same(&self, other: &dyn Section) -> bool;
}

/// A study's section with its keys.
#[derive(Clone, Debug)]
pub struct Given<S: Study> {
    /// The study.
    pub study: S,
    /// Its keys.
    pub config: S::Config,
}

impl<S: Study> Section for Given<S> {
    fn section(&self) -> &'static str {
        S::SECTION
    }
    fn check(&self, case: &Case) -> Vec<ParamError> {
        self.study.check(&self.config, case)
    }
    fn engine_problems_too(&self) -> bool {
        S::ENGINE_PROBLEMS_TOO
    }
    fn expand(&self, case: &Case) -> Case {
        self.study.expand(&self.config, case)
    }
    fn flow(&self, case: &Case) -> FlowMeasure {
        self.study.flow(&self.config, case)
    }
    fn columns(&self, case: &Case) -> Option<Arc<dyn StudyColumns>> {
        self.study.columns(&self.config, case)
    }
    fn stop_rule(&self, case: &Case) -> Option<Box<dyn RunObserver>> {
        self.study.stop_rule(&self.config, case)
    }
    fn stop_rule_words(&self, case: &Case) -> Option<String> {
        self.study.stop_rule_words(&self.config, case)
    }
    fn ending(&self, summary: &RunSummary) -> Option<String> {
        self.study.ending(&self.config, summary)
    }
    fn outcome(&self, summary: &RunSummary) -> Option<String> {
        self.study.outcome(&self.config, summary)
    }
    fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.config).unwrap_or_default()
    }
    fn config(&self) -> &dyn Any {
        &self.config
    }
    fn config_mut(&mut self) -> &mut dyn Any {
        &mut self.config
    }
    fn clone_box(&self) -> Box<dyn Section> {
        Box::new(self.clone())
    }
    fn same(&self, other: &dyn Section) -> bool {
        other.section() == S::SECTION
            && other
                .config()
                .downcast_ref::<S::Config>()
                .is_some_and(|c| *c == self.config)
    }
}

/// The study sections a case file gives, in the registry's order (a case is one study, so at
/// most one in a case that runs).
#[derive(Debug, Default)]
pub struct StudySections(pub Vec<Box<dyn Section>>);

impl Clone for StudySections {
    fn clone(&self) -> Self {
        StudySections(self.0.iter().map(|s| s.clone_box()).collect())
    }
}

impl PartialEq for StudySections {
    fn eq(&self, other: &Self) -> bool {
        self.0.len() == other.0.len() && self.0.iter().zip(&other.0).all(|(a, b)| a.same(&**b))
    }
}

impl StudySections {
    /// The keys of the section whose keys are a `T` (e.g. `get::<LflowConfig>()`).
    pub fn get<T: 'static>(&self) -> Option<&T> {
        self.0.iter().find_map(|s| s.config().downcast_ref::<T>())
    }

    /// The keys of the section whose keys are a `T`, to change them.
    pub fn get_mut<T: 'static>(&mut self) -> Option<&mut T> {
        self.0
            .iter_mut()
            .find_map(|s| s.config_mut().downcast_mut::<T>())
    }

    /// The section named `name`.
    pub fn named(&self, name: &str) -> Option<&dyn Section> {
        self.0.iter().find(|s| s.section() == name).map(|s| &**s)
    }

    /// The study the case runs: its one section (None: a plain case).
    pub fn running(&self) -> Option<&dyn Section> {
        self.0.first().map(|s| &**s)
    }
}

/// The studies a program knows: the case reader cuts their sections out of case files, the
/// runner expands and measures them, the command line adds their subcommands.
#[derive(Clone)]
pub struct Registry {
    studies: Vec<&'static dyn AnyStudy>,
}

impl Registry {
    /// The shipped studies ([`crate::SHIPPED_STUDIES`]).
    pub fn shipped() -> Registry {
        Registry {
            studies: crate::SHIPPED_STUDIES.to_vec(),
        }
    }

    /// This registry with `study` added (a study of a test or an example).
    pub fn with(mut self, study: &'static dyn AnyStudy) -> Registry {
        self.studies.push(study);
        self
    }

    /// The studies, in order.
    pub fn studies(&self) -> &[&'static dyn AnyStudy] {
        &self.studies
    }

    /// Whether `name` is the section of one of the studies.
    pub fn is_section(&self, name: &str) -> bool {
        self.studies.iter().any(|s| s.section() == name)
    }

    /// The study whose subcommand is `name`.
    pub fn command_of(&self, name: &str) -> Option<&'static dyn AnyStudy> {
        self.studies
            .iter()
            .copied()
            .find(|s| s.command().is_some_and(|c| c.get_name() == name))
    }
}

/// A study's problems with its keys as the case reader lists them: "key `KEY` = VALUE:
/// ALLOWED" (a missing one: "key `KEY`: missing; expected ...").
pub fn problem_line(e: &ParamError) -> String {
    if e.is_missing() {
        format!("key `{}`: {}", e.key, e.allowed)
    } else {
        format!("key `{}` = {}: {}", e.key, e.value, e.allowed)
    }
}
