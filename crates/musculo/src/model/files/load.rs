//! Loading: both files read and parsed (the URDF through [`super::urdf_read`]), the TOML's error
//! context (file, line, field), and the entry point [`load()`] that runs the per-part loaders of
//! [`super::parts`].

use super::*;

pub(super) struct TomlCx<'a> {
    pub(super) path: PathBuf,
    pub(super) text: &'a str,
}

impl TomlCx<'_> {
    pub(super) fn err(&self, field: impl Into<String>, message: impl Into<String>) -> ModelError {
        let field = field.into();
        ModelError::Toml {
            path: self.path.clone(),
            line: self.line_of(&field),
            field,
            message: message.into(),
        }
    }

    /// Best-effort line of a named entry: the line of `name = "<last name in the field path>"`.
    pub(super) fn line_of(&self, field: &str) -> Option<usize> {
        // Only `<list>.<name>…` fields name an entry (e.g. `muscles.rect_fem_r.path[2].body`).
        let mut parts = field.split('.');
        let list = parts.next()?;
        if list.contains('[') {
            return None;
        }
        let name = parts.next()?.split('[').next()?;
        let needle = format!("name = \"{name}\"");
        self.text
            .find(&needle)
            .map(|off| formats::toml::line_at(self.text, off))
    }
}

/// The parameter structs are not `deny_unknown_fields` (other modules own them), so their tables
/// are checked here: every key must be a field of the struct.
pub(super) fn check_param_keys(tc: &TomlCx<'_>) -> Result<(), ModelError> {
    // Syntax errors are reported (with their line) by the typed parse that follows.
    let Ok(doc) = tc.text.parse::<toml::Table>() else {
        return Ok(());
    };
    let keys = |v: toml::Value| -> Vec<String> {
        v.as_table()
            .map(|t| t.keys().cloned().collect())
            .unwrap_or_default()
    };
    let thelen = keys(to_value(&ThelenParams::OPENSIM_DEFAULTS));
    let actuator = keys(to_value(&CoordinateActuatorParams {
        optimal_force: 0.0,
        min_control: 0.0,
        max_control: 0.0,
        activation: Some(crate::forces::ActuatorActivation {
            activation_time_constant: 0.0,
            default_activation: 0.0,
        }),
    }));
    let activation = vec![
        "activation_time_constant".to_string(),
        "default_activation".to_string(),
    ];
    let limit = keys(to_value(&CoordinateLimitParams {
        upper_limit: 0.0,
        upper_stiffness: 0.0,
        lower_limit: 0.0,
        lower_stiffness: 0.0,
        damping: 0.0,
        transition: 0.0,
    }));
    let hc = keys(to_value(&HuntCrossleyParams {
        stiffness: 0.0,
        dissipation: 0.0,
        static_friction: 0.0,
        dynamic_friction: 0.0,
        viscous_friction: 0.0,
        transition_velocity: 0.0,
    }));
    let check =
        |field: String, table: Option<&toml::Value>, known: &[String]| -> Result<(), ModelError> {
            let Some(table) = table.and_then(|t| t.as_table()) else {
                return Ok(());
            };
            match table.keys().find(|k| !known.contains(k)) {
                Some(k) => {
                    let line = tc
                        .text
                        .find(&format!("\n{k} ="))
                        .map(|off| formats::toml::line_at(tc.text, off + 1));
                    Err(ModelError::Toml {
                        path: tc.path.clone(),
                        line,
                        field: format!("{field}.{k}"),
                        message: format!("unknown field (expected one of: {})", known.join(", ")),
                    })
                }
                None => Ok(()),
            }
        };
    let list = |key: &str| {
        doc.get(key)
            .and_then(|v| v.as_array())
            .cloned()
            .unwrap_or_default()
    };
    let name = |v: &toml::Value| {
        v.get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("?")
            .to_string()
    };
    for m in list("muscles") {
        check(
            format!("muscles.{}.params", name(&m)),
            m.get("params"),
            &thelen,
        )?;
    }
    for a in list("actuators") {
        let p = a.get("params");
        check(format!("actuators.{}.params", name(&a)), p, &actuator)?;
        check(
            format!("actuators.{}.params.activation", name(&a)),
            p.and_then(|p| p.get("activation")),
            &activation,
        )?;
    }
    for l in list("limit_forces") {
        check(
            format!("limit_forces.{}.params", name(&l)),
            l.get("params"),
            &limit,
        )?;
    }
    for h in list("contact_forces") {
        for (k, c) in h
            .get("contacts")
            .and_then(|c| c.as_array())
            .cloned()
            .unwrap_or_default()
            .iter()
            .enumerate()
        {
            check(
                format!("contact_forces.{}.contacts[{k}].params", name(&h)),
                c.get("params"),
                &hc,
            )?;
        }
    }
    Ok(())
}

pub(super) fn read(path: &Path) -> Result<String, ModelError> {
    std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        error: source,
    })
}

pub(in crate::model) fn load(stem: &Path) -> Result<Model, ModelError> {
    let urdf_path = with_ext(stem, "urdf");
    let toml_path = with_ext(stem, "toml");
    let toml_text = read(&toml_path)?;
    let urdf_text = read(&urdf_path)?;
    let tc = TomlCx {
        path: toml_path.clone(),
        text: &toml_text,
    };
    check_param_keys(&tc)?;
    let t: TomlModel =
        formats::toml::parse(&toml_text, &toml_path).map_err(|e| ModelError::Toml {
            path: e.file,
            line: e.line,
            field: e.field.unwrap_or_else(|| "(document)".into()),
            message: e.message,
        })?;
    if t.format != FORMAT {
        return Err(tc.err(
            "format",
            format!("`{}` is not supported (expected `{FORMAT}`)", t.format),
        ));
    }
    let uc = Urdf {
        path: urdf_path.clone(),
        text: Text::new(&urdf_text),
    };
    let robot = uc.read()?;
    let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
    for l in &robot.links {
        if links.insert(l.name.as_str(), l).is_some() {
            return Err(uc.err(uc.named("link", &l.name, 1), "name used twice"));
        }
    }
    let mut urdf_joints: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &robot.joints {
        if urdf_joints.insert(j.name.as_str(), j).is_some() {
            return Err(uc.err(uc.named("joint", &j.name, 1), "name used twice"));
        }
    }
    let s = Sources {
        tc,
        uc,
        t,
        links,
        urdf_joints,
        urdf_path: urdf_path.clone(),
        toml_path: toml_path.clone(),
        robot: &robot,
    };
    let bodies = load_bodies(&s)?;
    let mut model = load_skeleton(&s, bodies)?;
    load_chains(&s, &mut model)?;
    load_forces(&s, &mut model)?;
    load_contact(&s, &mut model)?;
    check_limits(&s, &model)?;
    model.validate().map_err(|e| e.in_file(toml_path.clone()))?;
    Ok(model)
}
