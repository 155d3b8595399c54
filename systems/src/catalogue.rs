//! The catalogue of built-in systems: each with its info and how it runs,
//! as `kanegen systems` and Python's `kanegen.systems()` list them.

use kanegen_runtime::SystemInfo;

use crate::Error;
use crate::registry::Resolved;

/// The info of every built-in system, `top` first (the pendulum for N = 1
/// stands for `pendulum:N`).
pub fn catalogue() -> Result<Vec<(String, SystemInfo, String)>, Error> {
    let top = kanegen_runtime::System::<8>::info(&crate::top::Bowl);
    let mut v = vec![(
        "top".to_string(),
        top,
        "--surface EXPR|bowl|flat|paraboloid; compiled for the built-in surfaces, tape otherwise"
            .to_string(),
    )];
    let sliding = crate::registry::resolve("top_sliding", false)?.info();
    v.push((
        "top_sliding".to_string(),
        sliding,
        "the top with no rolling constraint, friction at the contact an input (compiled on the bowl; `simulate --contact coulomb` runs it with Coulomb friction on any --surface, with the top's fall and loss-of-contact events); `simulate --system top_sliding` watches no events (no fall, no loss of contact: the CSV says so in a `# note:` line)".to_string(),
    ));
    let disk = crate::registry::resolve("rolling_disk", false)?.info();
    v.push(("rolling_disk".into(), disk, "compiled".into()));
    let bike = crate::registry::resolve("bicycle", false)?.info();
    v.push((
        "bicycle".into(),
        bike,
        "compiled; the pitch is dependent (configuration constraint); `kanegen eig` for its linear stability".into(),
    ));
    let rattleback = crate::registry::resolve("rattleback", false)?.info();
    v.push((
        "rattleback".into(),
        rattleback,
        "tape; Kane and Levinson's ellipsoid rolling on a plane, oriented by Euler parameters (e0 dependent on the unit norm); their start is the default --x0; `simulate --contact coulomb --mu-s A --mu-k B` rolls and slides it under Coulomb friction; `rattleback:paraboloid` is the same body with the paraboloid of the ellipsoid's vertex and curvatures there, rolling (docs/tops.md)".into(),
    ));
    let p = crate::registry::resolve("pendulum:1", false)?.info();
    v.push((
        "pendulum:N".into(),
        p,
        format!(
            "N = 1..{}; compiled for N = 1..4, tape otherwise; shown for N = 1",
            crate::registry::PENDULUM_CLI_MAX
        ),
    ));
    Ok(v)
}

/// What a generic run of system `name` does not check although the
/// system's physics has such limits, as the `# note:` line its CSV carries
/// after the header (issue 25.6): the generic `--system` path watches no
/// events, and `top_sliding` is the top, which falls and loses contact.
pub fn csv_note(name: &str) -> Option<&'static str> {
    (name == "top_sliding").then_some(
        "# note: --system top_sliding integrates the model as it is and watches no events: \
         no fall (tilt past the fall limit) and no loss of contact (normal force below 0) \
         ends the run, and the friction is the input fx, fy, fz (0 unless given), not \
         Coulomb's law; `kanegen simulate --contact coulomb` runs this model with both \
         events and Coulomb friction\n",
    )
}

/// `compiled` or `tape`.
pub fn describe(r: &Resolved) -> &'static str {
    if r.compiled { "compiled" } else { "tape" }
}

/// The catalogue as `kanegen systems --json` prints it: one object per
/// system with its name, how it runs, doc, state, parameters, inputs and
/// outputs.
pub fn json() -> Result<serde_json::Value, Error> {
    let cat = catalogue()?;
    let v: Vec<serde_json::Value> = cat
        .iter()
        .map(|(name, info, how)| {
            serde_json::json!({
                "name": name,
                "how": how,
                "doc": info.doc,
                "state": info.state,
                "coordinates": info.n_coordinates,
                "params": info.params,
                "inputs": info.inputs,
                "outputs": info.outputs,
            })
        })
        .collect();
    Ok(serde_json::Value::Array(v))
}
