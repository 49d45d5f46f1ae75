//! URDF text to [`UrdfModel`]: XML, then elements, then the tree checks.

use super::{
    Collision, Geometry, JointType, MAX_LENGTH, MAX_LIMIT, UrdfError, UrdfJoint, UrdfLimits,
    UrdfLink, UrdfModel,
};
use crate::math::{Isometry3, Real, UnitQuaternion, Vector3};
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::f64::consts::PI;

/// At most this many names in an error's list.
const LISTED: usize = 8;

/// Parses `text` as XML with DTDs refused (roxmltree's default), checking
/// `limits.max_bytes` first.
pub(super) fn document<'a>(text: &'a str, limits: &UrdfLimits) -> Result<Document<'a>, UrdfError> {
    if text.len() > limits.max_bytes {
        return Err(UrdfError::TooLarge {
            what: "bytes",
            max: limits.max_bytes,
        });
    }
    let options = roxmltree::ParsingOptions::default();
    debug_assert!(!options.allow_dtd);
    Document::parse_with_options(text, options).map_err(|e| match e {
        roxmltree::Error::DtdDetected => UrdfError::Dtd,
        e => {
            let (line, column) = match e {
                // roxmltree reports 1:1 for a document cut short: name its end instead.
                roxmltree::Error::UnexpectedEndOfStream
                | roxmltree::Error::UnclosedRootNode
                | roxmltree::Error::NoRootNode => end_position(text),
                _ => (e.pos().row, e.pos().col),
            };
            let message = e.to_string();
            // The message ends with the position we report apart.
            let message = message
                .strip_suffix(&format!(" at {}", e.pos()))
                .unwrap_or(&message)
                .to_string();
            UrdfError::Xml {
                message,
                line,
                column,
            }
        }
    })
}

/// The 1-based line and column just past the end of `text`.
fn end_position(text: &str) -> (u32, u32) {
    let line = text.bytes().filter(|&b| b == b'\n').count() + 1;
    let column = text.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    let clamp = |v: usize| u32::try_from(v).unwrap_or(u32::MAX);
    (clamp(line), clamp(column))
}

/// The root element, which must be `<robot>`.
pub(super) fn robot_root<'a, 'i>(doc: &'a Document<'i>) -> Result<Node<'a, 'i>, UrdfError> {
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(UrdfError::NoRobot {
            found: root.tag_name().name().to_string(),
        });
    }
    Ok(root)
}

/// The element children of `node` called `name`.
pub(super) fn children<'a, 'i: 'a>(
    node: Node<'a, 'i>,
    name: &'static str,
) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == name)
}

fn child<'a, 'i: 'a>(node: Node<'a, 'i>, name: &'static str) -> Option<Node<'a, 'i>> {
    children(node, name).next()
}

/// A required, non-empty attribute.
pub(super) fn required<'a>(
    node: Node<'a, '_>,
    attr: &str,
    field: String,
) -> Result<&'a str, UrdfError> {
    match node.attribute(attr) {
        Some(v) if !v.trim().is_empty() => Ok(v),
        _ => Err(UrdfError::MissingAttribute { field }),
    }
}

/// One number in `[-bound, bound]`.
fn number(text: &str, field: &str, bound: Real) -> Result<Real, UrdfError> {
    let v: Real = text.trim().parse().map_err(|_| UrdfError::Malformed {
        field: field.to_string(),
        value: text.to_string(),
        expected: "a number".into(),
    })?;
    check_number(v, field, bound)
}

fn check_number(v: Real, field: &str, bound: Real) -> Result<Real, UrdfError> {
    if !v.is_finite() {
        return Err(UrdfError::NotFinite {
            field: field.to_string(),
        });
    }
    if v.abs() > bound {
        return Err(UrdfError::OutOfRange {
            field: field.to_string(),
            value: v,
            low: -bound,
            high: bound,
        });
    }
    Ok(v)
}

/// Exactly three space-separated numbers in `[-bound, bound]`.
fn triple(text: &str, field: &str, bound: Real) -> Result<[Real; 3], UrdfError> {
    let malformed = || UrdfError::Malformed {
        field: field.to_string(),
        value: text.to_string(),
        expected: "3 numbers separated by spaces".into(),
    };
    let mut out = [0.0; 3];
    let mut words = text.split_ascii_whitespace();
    for slot in &mut out {
        let w = words.next().ok_or_else(malformed)?;
        *slot = w.parse().map_err(|_| malformed())?;
    }
    if words.next().is_some() {
        return Err(malformed());
    }
    for v in out {
        check_number(v, field, bound)?;
    }
    Ok(out)
}

/// An optional attribute of three numbers, `default` when absent.
fn triple_attr(
    node: Node<'_, '_>,
    attr: &str,
    field: &str,
    bound: Real,
    default: [Real; 3],
) -> Result<[Real; 3], UrdfError> {
    match node.attribute(attr) {
        Some(text) => triple(text, &format!("{field}.{attr}"), bound),
        None => Ok(default),
    }
}

/// An optional attribute holding one number.
fn number_attr(
    node: Node<'_, '_>,
    attr: &str,
    field: &str,
    bound: Real,
) -> Result<Option<Real>, UrdfError> {
    node.attribute(attr)
        .map(|text| number(text, &format!("{field}.{attr}"), bound))
        .transpose()
}

/// A required attribute holding one number that must be positive.
fn positive_attr(node: Node<'_, '_>, attr: &str, field: &str) -> Result<Real, UrdfError> {
    let field = format!("{field}.{attr}");
    let v = number(required(node, attr, field.clone())?, &field, MAX_LENGTH)?;
    if v <= 0.0 {
        return Err(UrdfError::NotPositive { field, value: v });
    }
    Ok(v)
}

/// The URDF rotation of `rpy`: `Rz(yaw) Ry(pitch) Rx(roll)`.
pub(super) fn rpy_rotation([roll, pitch, yaw]: [Real; 3]) -> UnitQuaternion {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll)
}

/// The pose of an element's `<origin>` child (identity when absent).
fn origin(node: Node<'_, '_>, field: &str) -> Result<Isometry3, UrdfError> {
    let Some(o) = child(node, "origin") else {
        return Ok(Isometry3::identity());
    };
    let field = format!("{field}.origin");
    let xyz = triple_attr(o, "xyz", &field, MAX_LENGTH, [0.0; 3])?;
    let rpy = triple_attr(o, "rpy", &field, MAX_LIMIT, [0.0; 3])?;
    Ok(Isometry3::from_parts(
        Vector3::from(xyz).into(),
        rpy_rotation(rpy),
    ))
}

fn geometry(collision: Node<'_, '_>, field: &str) -> Result<Geometry, UrdfError> {
    let gfield = format!("{field}.geometry");
    let g = child(collision, "geometry").ok_or_else(|| UrdfError::MissingElement {
        field: gfield.clone(),
    })?;
    let shape = g
        .children()
        .find(|c| c.is_element())
        .ok_or_else(|| UrdfError::MissingElement {
            field: format!("{gfield}.(box|cylinder|sphere|mesh)"),
        })?;
    let kind = shape.tag_name().name();
    let sfield = format!("{gfield}.{kind}");
    Ok(match kind {
        "sphere" => Geometry::Sphere {
            radius: positive_attr(shape, "radius", &sfield)?,
        },
        "cylinder" => Geometry::Cylinder {
            radius: positive_attr(shape, "radius", &sfield)?,
            length: positive_attr(shape, "length", &sfield)?,
        },
        "box" => {
            let f = format!("{sfield}.size");
            let size = triple(required(shape, "size", f.clone())?, &f, MAX_LENGTH)?;
            if let Some(&v) = size.iter().find(|&&v| v <= 0.0) {
                return Err(UrdfError::NotPositive { field: f, value: v });
            }
            Geometry::Box { size }
        }
        "mesh" => {
            let filename = required(shape, "filename", format!("{sfield}.filename"))?;
            let scale = triple_attr(shape, "scale", &sfield, MAX_LENGTH, [1.0; 3])?;
            if let Some(&v) = scale.iter().find(|&&v| v <= 0.0) {
                return Err(UrdfError::NotPositive {
                    field: format!("{sfield}.scale"),
                    value: v,
                });
            }
            Geometry::Mesh {
                filename: filename.to_string(),
                scale,
            }
        }
        other => {
            return Err(UrdfError::UnknownGeometry {
                field: gfield,
                kind: other.to_string(),
            });
        }
    })
}

fn link(
    node: Node<'_, '_>,
    index: usize,
    geometries: &mut usize,
    limits: &UrdfLimits,
) -> Result<UrdfLink, UrdfError> {
    let name = required(node, "name", format!("link#{index}.name"))?.to_string();
    let field = format!("link[{name}]");
    let mut collisions = Vec::new();
    for (k, c) in children(node, "collision").enumerate() {
        *geometries += 1;
        if *geometries > limits.max_geometries {
            return Err(UrdfError::TooLarge {
                what: "collision geometries",
                max: limits.max_geometries,
            });
        }
        let cfield = format!("{field}.collision[{k}]");
        collisions.push(Collision {
            origin: origin(c, &cfield)?,
            geometry: geometry(c, &cfield)?,
        });
    }
    Ok(UrdfLink { name, collisions })
}

/// A joint as read, its links still by name.
struct RawJoint {
    joint: UrdfJoint,
    parent: String,
    child: String,
}

fn joint(node: Node<'_, '_>, index: usize) -> Result<RawJoint, UrdfError> {
    let name = required(node, "name", format!("joint#{index}.name"))?.to_string();
    let field = format!("joint[{name}]");
    let kind = match required(node, "type", format!("{field}.type"))? {
        "revolute" => JointType::Revolute,
        "continuous" => JointType::Continuous,
        "prismatic" => JointType::Prismatic,
        "fixed" => JointType::Fixed,
        t @ ("floating" | "planar") => {
            return Err(UrdfError::Unsupported {
                joint: name,
                what: format!("type {t:?}"),
            });
        }
        t => {
            return Err(UrdfError::UnknownJointType {
                joint: name,
                kind: t.to_string(),
            });
        }
    };
    let link_of = |which: &'static str| -> Result<String, UrdfError> {
        let f = format!("{field}.{which}");
        let el =
            child(node, which).ok_or_else(|| UrdfError::MissingElement { field: f.clone() })?;
        Ok(required(el, "link", format!("{f}.link"))?.to_string())
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let origin = origin(node, &field)?;
    let mut joint = UrdfJoint {
        name,
        kind,
        parent: 0,
        child: 0,
        origin,
        axis: Vector3::x(),
        lower: 0.0,
        upper: 0.0,
        velocity: None,
        effort: None,
    };
    if kind.is_movable() {
        if child(node, "mimic").is_some() {
            return Err(UrdfError::Unsupported {
                joint: joint.name,
                what: "<mimic>".into(),
            });
        }
        if let Some(a) = child(node, "axis") {
            let axis = Vector3::from(triple_attr(
                a,
                "xyz",
                &format!("{field}.axis"),
                MAX_LENGTH,
                [1.0, 0.0, 0.0],
            )?);
            let norm = axis.norm();
            // Finite components below MAX_LENGTH: the norm is finite; tiny ones are zero.
            if norm < 1e-12 {
                return Err(UrdfError::ZeroAxis { joint: joint.name });
            }
            joint.axis = axis / norm;
        }
        let lfield = format!("{field}.limit");
        let limit = child(node, "limit");
        if let Some(l) = limit {
            joint.velocity = number_attr(l, "velocity", &lfield, MAX_LENGTH)?;
            joint.effort = number_attr(l, "effort", &lfield, MAX_LENGTH)?;
        }
        if kind == JointType::Continuous {
            (joint.lower, joint.upper) = (-PI, PI);
        } else {
            let l = limit.ok_or(UrdfError::MissingElement {
                field: lfield.clone(),
            })?;
            let bound = if kind == JointType::Revolute {
                MAX_LIMIT
            } else {
                MAX_LENGTH
            };
            joint.lower = number_attr(l, "lower", &lfield, bound)?.unwrap_or(0.0);
            joint.upper = number_attr(l, "upper", &lfield, bound)?.unwrap_or(0.0);
            if joint.lower > joint.upper {
                return Err(UrdfError::LimitsInverted {
                    joint: joint.name,
                    lower: joint.lower,
                    upper: joint.upper,
                });
            }
        }
    }
    Ok(RawJoint {
        joint,
        parent,
        child: child_link,
    })
}

fn first_names<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    names.take(LISTED).map(str::to_string).collect()
}

pub(super) fn parse(text: &str, limits: &UrdfLimits) -> Result<UrdfModel, UrdfError> {
    let doc = document(text, limits)?;
    let root = robot_root(&doc)?;
    let name = root.attribute("name").unwrap_or_default().to_string();

    let mut links = Vec::new();
    let mut geometries = 0;
    for (i, node) in children(root, "link").enumerate() {
        if i >= limits.max_links {
            return Err(UrdfError::TooLarge {
                what: "links",
                max: limits.max_links,
            });
        }
        links.push(link(node, i, &mut geometries, limits)?);
    }
    if links.is_empty() {
        return Err(UrdfError::NoLinks);
    }
    let mut index: HashMap<&str, usize> = HashMap::with_capacity(links.len());
    for (i, l) in links.iter().enumerate() {
        if index.insert(l.name.as_str(), i).is_some() {
            return Err(UrdfError::DuplicateName {
                field: format!("link#{i}.name"),
                name: l.name.clone(),
            });
        }
    }

    let mut joints: Vec<UrdfJoint> = Vec::new();
    let mut joint_names: HashMap<String, usize> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (i, node) in children(root, "joint").enumerate() {
        if i >= limits.max_joints {
            return Err(UrdfError::TooLarge {
                what: "joints",
                max: limits.max_joints,
            });
        }
        let RawJoint {
            mut joint,
            parent,
            child,
        } = joint(node, i)?;
        if joint_names.insert(joint.name.clone(), i).is_some() {
            return Err(UrdfError::DuplicateName {
                field: format!("joint#{i}.name"),
                name: joint.name,
            });
        }
        let jname = joint.name.clone();
        let find = |which: &str, link: String| {
            index
                .get(link.as_str())
                .copied()
                .ok_or(UrdfError::UnknownLink {
                    field: format!("joint[{jname}].{which}.link"),
                    link,
                })
        };
        joint.parent = find("parent", parent)?;
        joint.child = find("child", child)?;
        if let Some(first) = parent_joint[joint.child] {
            return Err(UrdfError::TwoParents {
                link: links[joint.child].name.clone(),
                first: joints[first].name.clone(),
                second: joint.name,
            });
        }
        parent_joint[joint.child] = Some(i);
        child_joints[joint.parent].push(i);
        joints.push(joint);
    }

    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    if roots.len() > 1 {
        return Err(UrdfError::SeveralRoots {
            roots: first_names(roots.iter().map(|&l| links[l].name.as_str())),
        });
    }
    // With every non-root link having one parent, the links not reachable from the root
    // (all of them when there is no root) lie on or below a cycle.
    let mut reached = vec![false; links.len()];
    if let Some(&r) = roots.first() {
        let mut stack = vec![r];
        reached[r] = true;
        while let Some(l) = stack.pop() {
            for &j in &child_joints[l] {
                let c = joints[j].child;
                if !reached[c] {
                    reached[c] = true;
                    stack.push(c);
                }
            }
        }
    }
    if let (Some(&root), true) = (roots.first(), reached.iter().all(|&r| r)) {
        Ok(UrdfModel {
            name,
            links,
            joints,
            root,
            parent_joint,
            child_joints,
        })
    } else {
        Err(UrdfError::Cycle {
            links: first_names(
                (0..links.len())
                    .filter(|&l| !reached[l])
                    .map(|l| links[l].name.as_str()),
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Matrix3;

    #[test]
    fn rpy_is_fixed_axis_roll_pitch_yaw() {
        let (r, p, y): (Real, Real, Real) = (0.3, -0.7, 1.9);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, r.cos(), -r.sin(), 0.0, r.sin(), r.cos());
        let ry = Matrix3::new(p.cos(), 0.0, p.sin(), 0.0, 1.0, 0.0, -p.sin(), 0.0, p.cos());
        let rz = Matrix3::new(y.cos(), -y.sin(), 0.0, y.sin(), y.cos(), 0.0, 0.0, 0.0, 1.0);
        let expected = rz * ry * rx;
        let got = rpy_rotation([r, p, y]).to_rotation_matrix().into_inner();
        assert!((got - expected).abs().max() < 1e-15, "{got} vs {expected}");
    }

    #[test]
    fn triples_need_exactly_three_finite_numbers() {
        assert_eq!(triple(" 1  2\t3 ", "f", 10.0), Ok([1.0, 2.0, 3.0]));
        for bad in ["1 2", "1 2 3 4", "1 x 3", "", "1,2,3"] {
            assert!(
                matches!(triple(bad, "f", 10.0), Err(UrdfError::Malformed { ref field, .. }) if field == "f"),
                "{bad:?}"
            );
        }
        assert!(matches!(
            triple("1 nan 3", "f", 10.0),
            Err(UrdfError::NotFinite { .. })
        ));
        assert!(matches!(
            triple("1 inf 3", "f", 10.0),
            Err(UrdfError::NotFinite { .. })
        ));
        assert!(matches!(
            triple("1 1e400 3", "f", 10.0),
            Err(UrdfError::NotFinite { .. })
        ));
        assert!(matches!(
            triple("1 11 3", "f", 10.0),
            Err(UrdfError::OutOfRange { .. })
        ));
    }
}
