//! `pushrec robot init URDF`: writes a `robot.toml` for a URDF (see
//! [`pushrec_codegen::init`]) and checks that it loads.

use pushrec_codegen::init::{init_robot, InitOptions, RobotInit};
use pushrec_codegen::Robot;
use std::path::{Component, Path, PathBuf};

/// What to initialise and where.
#[derive(Clone, Debug, PartialEq)]
pub struct InitRequest {
    /// The URDF.
    pub urdf: PathBuf,
    /// Folder of the new robot.toml (default: the URDF's folder).
    pub out: Option<PathBuf>,
    /// Height and knee direction.
    pub options: InitOptions,
    /// Copy the URDF into `out` instead of naming it by a relative path.
    pub copy_urdf: bool,
    /// Overwrite an existing robot.toml.
    pub force: bool,
}

/// What `init` wrote.
#[derive(Clone, Debug)]
pub struct Written {
    /// The robot.toml written.
    pub toml_path: PathBuf,
    /// The URDF as robot.toml names it.
    pub urdf_ref: String,
    /// What was found and chosen.
    pub init: RobotInit,
}

/// Finds the legs, solves the stance, writes `robot.toml` and checks that it loads.
pub fn init(request: &InitRequest) -> Result<Written, String> {
    let urdf = &request.urdf;
    let urdf_text =
        std::fs::read_to_string(urdf).map_err(|e| format!("{}: cannot read: {e}", urdf.display()))?;
    let init = init_robot(&urdf_text, urdf, &request.options).map_err(|e| e.to_string())?;
    let out = match &request.out {
        Some(dir) => dir.clone(),
        None => urdf.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let out = if out.as_os_str().is_empty() { PathBuf::from(".") } else { out };
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: cannot create: {e}", out.display()))?;
    let toml_path = out.join("robot.toml");
    if toml_path.exists() && !request.force {
        return Err(format!("{} exists; pass --force to overwrite it", toml_path.display()));
    }
    let urdf_ref = if request.copy_urdf { copy_into(urdf, &out)? } else { relative_path(urdf, &out)? };
    let text = init.robot_toml(&urdf_ref);
    let robot = Robot::from_texts(&text, &toml_path, &urdf_text, urdf)
        .map_err(|e| format!("the robot.toml init wrote does not load (please report this): {e}"))?;
    if robot.model.legs.iter().zip(&init.legs).any(|(a, b)| a.joints != b.joints) {
        return Err("the robot.toml init wrote loads with other legs (please report this)".into());
    }
    std::fs::write(&toml_path, text).map_err(|e| format!("{}: cannot write: {e}", toml_path.display()))?;
    Ok(Written { toml_path, urdf_ref, init })
}

/// Copies `urdf` into `out` (unless it is there already); its file name.
fn copy_into(urdf: &Path, out: &Path) -> Result<String, String> {
    let name = urdf.file_name().ok_or_else(|| format!("{}: not a file", urdf.display()))?;
    let target = out.join(name);
    let same = match (urdf.canonicalize(), target.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if !same {
        std::fs::copy(urdf, &target)
            .map_err(|e| format!("cannot copy {} to {}: {e}", urdf.display(), target.display()))?;
    }
    Ok(name.to_string_lossy().into_owned())
}

/// The path of `file` relative to the folder `dir`, with `/` separators;
/// absolute if the two share no folder below the file system's root.
pub fn relative_path(file: &Path, dir: &Path) -> Result<String, String> {
    let canonical = |p: &Path| p.canonicalize().map_err(|e| format!("{}: {e}", p.display()));
    let (file, dir) = (canonical(file)?, canonical(dir)?);
    let (f, d): (Vec<Component>, Vec<Component>) = (file.components().collect(), dir.components().collect());
    let common = f.iter().zip(&d).take_while(|(a, b)| a == b).count();
    if common <= 1 {
        return Ok(file.to_string_lossy().into_owned());
    }
    let mut parts: Vec<String> = vec!["..".to_string(); d.len() - common];
    parts.extend(f[common..].iter().map(|c| c.as_os_str().to_string_lossy().into_owned()));
    Ok(parts.join("/"))
}
