//! `post-opt variables`: the state-variable catalogue; `post-opt planets`:
//! the planet presets.

use post_opt::models::planet::Planet;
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

pub fn planets() -> Result<Exit, CliError> {
    let mut out = format!(
        "{:<12} {:>16} {:>16} {:>18} {:>13} {:>13} {:>13} {:>14}\n",
        "model", "equatorial [m]", "polar [m]", "mu [m3/s2]", "j2", "j3", "j4", "omega [rad/s]"
    );
    for (name, p) in [
        ("spherical", Planet::spherical()),
        ("fisher_1960", Planet::fisher_1960()),
        ("smithsonian", Planet::smithsonian()),
    ] {
        out += &format!(
            "{:<12} {:>16.4} {:>16.4} {:>18.10e} {:>13.6e} {:>13.6e} {:>13.6e} {:>14.6e}\n",
            name,
            p.equatorial_radius_m,
            p.polar_radius_m,
            p.mu_m3ps2,
            p.j2,
            p.j3,
            p.j4,
            p.rotation_rate_radps
        );
    }
    out += "(custom: give radius_m or equatorial_radius_m/polar_radius_m, mu_m3ps2 and rotation_rate_radps; any key overrides a preset)\n";
    emit(&out);
    Ok(Exit::Done)
}
