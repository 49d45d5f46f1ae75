//! SRDF: the link pairs whose self-collisions are never checked.

use super::parse::{children, document, required, robot_root};
use super::{UrdfError, UrdfLimits, UrdfModel};

/// The `<disable_collisions link1 link2 reason>` pairs of an SRDF document, in document
/// order, with the default [`UrdfLimits`] (only `max_bytes` applies). Everything else in
/// the SRDF (groups, states, end effectors, virtual joints) is ignored.
///
/// # Errors
/// As [`parse_srdf_with`].
pub fn parse_srdf(srdf: &str, model: &UrdfModel) -> Result<Vec<(String, String)>, UrdfError> {
    parse_srdf_with(srdf, model, &UrdfLimits::default())
}

/// As [`parse_srdf`], within `limits.max_bytes`.
///
/// # Errors
/// [`UrdfError::TooLarge`], [`UrdfError::Dtd`], [`UrdfError::Xml`],
/// [`UrdfError::NoRobot`]; [`UrdfError::MissingAttribute`] for a pair without `link1` or
/// `link2`; [`UrdfError::UnknownLink`] for a link the model does not have (field
/// `disable_collisions[K].link1`, K counting from 0).
///
/// # Complexity
/// `O(bytes + pairs * links)`.
pub fn parse_srdf_with(
    srdf: &str,
    model: &UrdfModel,
    limits: &UrdfLimits,
) -> Result<Vec<(String, String)>, UrdfError> {
    let doc = document(srdf, limits)?;
    let root = robot_root(&doc)?;
    let mut pairs = Vec::new();
    for (k, node) in children(root, "disable_collisions").enumerate() {
        let link = |attr: &str| -> Result<String, UrdfError> {
            let field = format!("disable_collisions[{k}].{attr}");
            let name = required(node, attr, field.clone())?;
            match model.link_index(name) {
                Some(_) => Ok(name.to_string()),
                None => Err(UrdfError::UnknownLink {
                    field,
                    link: name.to_string(),
                }),
            }
        };
        let a = link("link1")?;
        let b = link("link2")?;
        pairs.push((a, b));
    }
    Ok(pairs)
}
