//! `post-opt variables`: the state-variable catalogue.

use post_opt::state::{Level, Var};

use super::{CliError, Exit, emit};

pub fn run() -> Result<Exit, CliError> {
    let mut out = format!(
        "{:<34} {:<7} {:<26} {}\n",
        "key", "unit", "usable in", "meaning"
    );
    out +=
        "(every variable can also be an objective, a constraint, a CSV column and a batch key)\n";
    for v in Var::ALL {
        let usable = match v.level() {
            Level::State => "steering, tables, events",
            Level::Attitude => "tables, events",
            Level::Force => "events",
        };
        out += &format!(
            "{:<34} {:<7} {:<26} {}\n",
            v.key(),
            v.unit(),
            usable,
            v.description()
        );
    }
    emit(&out);
    Ok(Exit::Done)
}
