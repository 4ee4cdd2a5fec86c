//! ExecuteAction (Figure 6, line 8): a RobotAction expands into its CRCL command sequence with
//! parameters bound from the action's arguments and SystemConstants; a VisionAction runs its
//! vision primitives and binds their results (late binding, section 3.2).

use std::collections::HashMap;

use crcl::CrclCommand;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ontology::skill::basis::{self, VisionPrimitive};
use ontology::skill::{Arg, ArgValue, CrclCommandTemplate, SkillSet, VisionStep};
use wire::msg::{self, CrclCommandRecord, VisionQuery, locate::Target, vision_query::Query};

use crate::robot::{CommandFailure, Robot};
use crate::spatial::Body;
use crate::state::{ConstantValue, WorldState};
use crate::vision::{VisionError, VisionSource, checked, isometry_of};
use crate::world_model::{StoredConstant, WorldModel, WorldModelError, pose_text};

/// How close a located part must be to a slot pose to fill it, metres.
pub const SLOT_FILLED_WITHIN: f64 = 0.01;

/// How close an object's top must be to the tool point for the gripper to be holding it.
const HELD_WITHIN: f64 = 0.02;

/// Why an action could not be executed.
#[derive(Debug, thiserror::Error)]
pub enum ExecError {
    /// A CRCL command ended in error (the StateDescription says why).
    #[error(transparent)]
    Command(#[from] CommandFailure),
    /// Vision failed.
    #[error(transparent)]
    Vision(#[from] VisionError),
    /// An argument could not be bound.
    #[error("binding {what}: {why}")]
    Binding {
        /// The argument.
        what: String,
        /// Why it has no value.
        why: String,
    },
    /// A vision primitive found nothing.
    #[error("{primitive} found nothing for {args}")]
    NotFound {
        /// The primitive.
        primitive: String,
        /// Its arguments.
        args: String,
    },
    /// The world model could not record a result.
    #[error(transparent)]
    WorldModel(#[from] WorldModelError),
    /// The primitive is outside what this executor implements.
    #[error("{0} is not supported by this cell's executor")]
    Unsupported(String),
}

/// What the cell is driven through.
pub struct CellIo<'a> {
    /// The robot controller.
    pub robot: &'a mut Robot,
    /// The vision system.
    pub vision: &'a dyn VisionSource,
    /// The execution world model.
    pub model: &'a WorldModel,
}

/// Parameter name to object name.
pub type Binding = HashMap<String, String>;

/// The pose the gantry's tool points down in (CRCL tool z along world -z).
fn tool_down(p: Vector3<f64>) -> Isometry3<f64> {
    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    Isometry3::from_parts(Translation3::from(p), r)
}

/// A SystemConstant's fixed pose, written `x y z roll pitch yaw` (metres, radians).
fn fixed_pose(text: &str) -> Option<Isometry3<f64>> {
    let v: Vec<f64> = text
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .ok()?;
    let [x, y, z, r, p, w] = v[..] else {
        return None;
    };
    Some(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, w),
    ))
}

/// A body for an object at a pose, if it has a shape (a kit takes its tray's).
fn body_at(state: &WorldState, object: &str, pose: &Isometry3<f64>) -> Option<Body> {
    let shape_owner = state
        .occupies
        .get(object)
        .and_then(|v| v.first())
        .map_or(object, String::as_str);
    let shape = state.workstation.shape_of(shape_owner)?;
    Body::from_shape(object.to_string(), *pose, shape).ok()
}

/// The top centre of an object at a pose: where a tool meets it from above.
fn top_centre(state: &WorldState, object: Option<&str>, pose: &Isometry3<f64>) -> Vector3<f64> {
    match object.and_then(|o| body_at(state, o, pose)) {
        Some(b) => {
            let e = b.extents();
            Vector3::new(
                (e[0][0] + e[0][1]) / 2.0,
                (e[1][0] + e[1][1]) / 2.0,
                e[2][1],
            )
        }
        None => pose.translation.vector,
    }
}

/// The object the gripper holds: the detected object whose top is at the tool point.
pub fn held_object(state: &WorldState) -> Option<String> {
    let robot = state.robot.as_ref().filter(|r| r.holding)?;
    let tip = robot.tool.translation.vector;
    state
        .detected
        .iter()
        .filter_map(|n| {
            let pose = state.poses.get(n)?;
            let body = body_at(state, n, pose)?;
            let top = top_centre(state, Some(n), pose);
            let d = (top - tip).norm();
            (d <= HELD_WITHIN).then(|| (d, n.clone(), body))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, n, _)| n)
}

/// The height of a held object, which raises every target so that it arrives on top.
fn held_height(state: &WorldState) -> f64 {
    held_object(state)
        .and_then(|n| {
            let b = body_at(state, &n, state.poses.get(&n)?)?;
            let e = b.extents();
            Some(e[2][1] - e[2][0])
        })
        .unwrap_or(0.0)
}

/// Where the tool goes for a pose argument: the top of the object it names (or the pose
/// itself for a slot or an object without a shape), raised by what the gripper holds.
fn tool_target(
    state: &WorldState,
    arg: &Arg,
    binding: &Binding,
    skills: &SkillSet,
) -> Result<Isometry3<f64>, ExecError> {
    let fail = |why: &str| ExecError::Binding {
        what: format!("{:?}", arg.value),
        why: why.to_string(),
    };
    let (object, pose) = match &arg.value {
        ArgValue::Param(p) => {
            let o = binding.get(p).ok_or_else(|| fail("unbound parameter"))?;
            let at = state.occupies.get(o).and_then(|v| v.first()).unwrap_or(o);
            let pose = state.poses.get(at).ok_or_else(|| fail("no pose known"))?;
            (Some(o.clone()), *pose)
        }
        ArgValue::Constant(c) => match state.constants.get(c) {
            Some(ConstantValue::Pose {
                pose, of_object, ..
            }) => (of_object.clone(), *pose),
            _ => {
                let fixed = skills
                    .constant(c)
                    .and_then(|k| k.value.as_deref())
                    .and_then(fixed_pose)
                    .ok_or_else(|| fail("the SystemConstant holds no pose"))?;
                return Ok(tool_down(fixed.translation.vector));
            }
        },
        _ => return Err(fail("a literal is not a pose")),
    };
    let top = top_centre(state, object.as_deref(), &pose);
    Ok(tool_down(top + Vector3::new(0.0, 0.0, held_height(state))))
}

/// A number argument: a literal or a numeric SystemConstant.
fn number(state: &WorldState, arg: &Arg) -> Result<f64, ExecError> {
    let fail = |why: &str| ExecError::Binding {
        what: format!("{:?}", arg.value),
        why: why.to_string(),
    };
    match &arg.value {
        ArgValue::Literal(l) => l.trim().parse().map_err(|_| fail("not a number")),
        ArgValue::Constant(c) => match state.constants.get(c) {
            Some(ConstantValue::Number(v)) => Ok(*v),
            _ => Err(fail("the SystemConstant holds no number")),
        },
        _ => Err(fail("not a number")),
    }
}

/// A text argument.
fn text(state: &WorldState, arg: &Arg, binding: &Binding) -> String {
    match &arg.value {
        ArgValue::Literal(l) => l.clone(),
        ArgValue::Param(p) => binding.get(p).cloned().unwrap_or_default(),
        ArgValue::Constant(c) => match state.constants.get(c) {
            Some(ConstantValue::Text(t)) => t.clone(),
            _ => c.clone(),
        },
        ArgValue::Any(t) => t.clone(),
    }
}

/// One CRCL command of a robot action, bound.
pub fn bind_command(
    state: &WorldState,
    skills: &SkillSet,
    t: &CrclCommandTemplate,
    binding: &Binding,
) -> Result<CrclCommand, ExecError> {
    use basis::CrclCommand as C;
    let arg = |i: usize| {
        t.args.get(i).ok_or_else(|| ExecError::Binding {
            what: format!("{} argument {i}", t.command),
            why: "missing".into(),
        })
    };
    Ok(match t.command {
        C::InitCanon => CrclCommand::InitCanon,
        C::EndCanon => CrclCommand::EndCanon,
        C::CloseToolChanger => CrclCommand::CloseToolChanger,
        C::OpenToolChanger => CrclCommand::OpenToolChanger,
        C::MoveTo => CrclCommand::MoveTo {
            move_straight: false,
            end_position: crate::vision::crcl_pose(&tool_target(state, arg(0)?, binding, skills)?),
        },
        C::MoveThroughTo => {
            let waypoints = t
                .args
                .iter()
                .map(|a| {
                    tool_target(state, a, binding, skills).map(|p| crate::vision::crcl_pose(&p))
                })
                .collect::<Result<Vec<_>, _>>()?;
            CrclCommand::MoveThroughTo {
                move_straight: false,
                num_positions: waypoints.len() as i32,
                waypoints,
            }
        }
        C::Dwell => CrclCommand::Dwell {
            dwell_time: number(state, arg(0)?)?,
        },
        C::Message => CrclCommand::Message {
            message: text(state, arg(0)?, binding),
        },
        // Skill documents write the effector-neutral setting: 0 grasps, 1 releases. CRCL's
        // setting is the effector's own: a vacuum cup grasps when powered (1).
        C::SetEndEffector => {
            let s = number(state, arg(0)?)?.clamp(0.0, 1.0);
            let vacuum = state.robot.as_ref().is_some_and(|r| r.vacuum);
            CrclCommand::SetEndEffector {
                setting: if vacuum { 1.0 - s } else { s },
            }
        }
        // Rates are absolute, in SI units (m/s, m/s², rad/s, rad/s²) as everything the cell
        // sends.
        C::SetTransSpeed => CrclCommand::SetTransSpeed(rate(state, arg(0)?)?),
        C::SetTransAccel => CrclCommand::SetTransAccel(rate(state, arg(0)?)?),
        C::SetRotSpeed => CrclCommand::SetRotSpeed(rate(state, arg(0)?)?),
        C::SetRotAccel => CrclCommand::SetRotAccel(rate(state, arg(0)?)?),
        C::SetEndPoseTolerance => CrclCommand::SetEndPoseTolerance(tolerance(state, &t.args)?),
        C::SetIntermediatePoseTolerance => {
            CrclCommand::SetIntermediatePoseTolerance(tolerance(state, &t.args)?)
        }
        C::StopMotion => CrclCommand::StopMotion(crcl::StopCondition::Normal),
        C::SetMotionCoordination => CrclCommand::SetMotionCoordination {
            coordinated: t
                .args
                .first()
                .is_none_or(|a| text(state, a, binding).trim() != "false"),
        },
        C::ConfigureJointReports => CrclCommand::ConfigureJointReports {
            reset_all: true,
            reports: Vec::new(),
        },
        C::EnableGripper => CrclCommand::EnableGripper {
            gripper_name: first_text(state, t, binding),
            options: settings(state, t, binding, 1)?,
        },
        C::DisableGripper => CrclCommand::DisableGripper {
            gripper_name: first_text(state, t, binding),
        },
        C::EnableSensor => CrclCommand::EnableSensor {
            sensor_id: first_text(state, t, binding),
            options: settings(state, t, binding, 1)?,
        },
        C::DisableSensor => CrclCommand::DisableSensor {
            sensor_id: first_text(state, t, binding),
        },
        C::EnableRobotParameterStatus => CrclCommand::EnableRobotParameterStatus {
            robot_parameter_name: first_text(state, t, binding),
        },
        C::DisableRobotParameterStatus => CrclCommand::DisableRobotParameterStatus {
            robot_parameter_name: first_text(state, t, binding),
        },
        C::SetRobotParameters => CrclCommand::SetRobotParameters(settings(state, t, binding, 0)?),
        C::SetEndEffectorParameters => {
            CrclCommand::SetEndEffectorParameters(settings(state, t, binding, 0)?)
        }
        // Refused when the skill set is validated (`basis::CrclCommand::refusal`).
        C::SetLengthUnits
        | C::SetAngleUnits
        | C::SetForceUnits
        | C::SetTorqueUnits
        | C::ActuateJoints
        | C::MoveScrew
        | C::RunProgram
        | C::GetStatus => return Err(ExecError::Unsupported(t.command.to_string())),
    })
}

/// An absolute rate from a number argument; it must be positive and finite.
fn rate(state: &WorldState, arg: &Arg) -> Result<crcl::Rate, ExecError> {
    let v = number(state, arg)?;
    if !(v.is_finite() && v > 0.0) {
        return Err(ExecError::Binding {
            what: format!("{:?}", arg.value),
            why: format!("a rate must be positive and finite, not {v}"),
        });
    }
    Ok(crcl::Rate::absolute(v))
}

/// A pose tolerance from number arguments: the point tolerance (metres, every axis), then the
/// axis tolerance (radians) if given.
fn tolerance(state: &WorldState, args: &[Arg]) -> Result<crcl::PoseTolerance, ExecError> {
    let n = |i: usize| args.get(i).map(|a| number(state, a)).transpose();
    let point = n(0)?;
    let axis = n(1)?;
    Ok(crcl::PoseTolerance {
        x_point_tolerance: point,
        y_point_tolerance: point,
        z_point_tolerance: point,
        x_axis_tolerance: axis,
        z_axis_tolerance: axis,
        ..crcl::PoseTolerance::default()
    })
}

/// The first text argument, or an empty one.
fn first_text(state: &WorldState, t: &CrclCommandTemplate, binding: &Binding) -> String {
    t.args
        .first()
        .map(|a| text(state, a, binding))
        .unwrap_or_default()
}

/// `name=value` text arguments from the `from`-th on, as CRCL parameter settings.
fn settings(
    state: &WorldState,
    t: &CrclCommandTemplate,
    binding: &Binding,
    from: usize,
) -> Result<Vec<crcl::ParameterSetting>, ExecError> {
    t.args
        .iter()
        .skip(from)
        .map(|a| {
            let s = text(state, a, binding);
            let (name, value) = s.split_once('=').ok_or_else(|| ExecError::Binding {
                what: s.clone(),
                why: "a setting is written name=value".into(),
            })?;
            Ok(crcl::ParameterSetting::new(name.trim(), value.trim()))
        })
        .collect()
}

/// Run a robot action's CRCL sequence; every command's record is kept, also on failure.
pub async fn run_robot_action(
    io: &mut CellIo<'_>,
    state: &mut WorldState,
    skills: &SkillSet,
    commands: &[CrclCommandTemplate],
    binding: &Binding,
    records: &mut Vec<CrclCommandRecord>,
) -> Result<(), ExecError> {
    for t in commands {
        let body = bind_command(state, skills, t, binding)?;
        let (record, outcome) = io.robot.run(body).await;
        records.push(record);
        outcome?;
        // The next command's targets depend on what the robot now holds.
        if let Ok(r) = io.robot.report().await {
            state.robot = Some(r);
        }
    }
    Ok(())
}

/// Ask vision one thing.
async fn ask(vision: &dyn VisionSource, q: Query) -> Result<msg::VisionReply, VisionError> {
    vision
        .query(VisionQuery { query: Some(q) })
        .await
        .and_then(checked)
}

/// Locate by a target; the first sighting not set aside, with its name.
async fn locate(
    vision: &dyn VisionSource,
    state: &WorldState,
    target: Target,
) -> Result<Option<(String, Isometry3<f64>, f64)>, VisionError> {
    let reply = ask(
        vision,
        Query::Locate(msg::Locate {
            target: Some(target),
            region: None,
        }),
    )
    .await?;
    let at = reply.timestamp_ms as f64 / 1000.0;
    Ok(reply
        .objects
        .iter()
        .find(|o| !state.rejected.contains(&o.name) && !in_a_slot(state, &o.name))
        .map(|o| (o.name.clone(), isometry_of(&o.pose.unwrap_or_default()), at)))
}

/// Whether a part already fills a kit slot (it is not there to be taken).
pub fn in_a_slot(state: &WorldState, part: &str) -> bool {
    let Some(p) = state.poses.get(part) else {
        return false;
    };
    slots(state).iter().any(|(_, _, sku, at)| {
        state.seen_skus.get(part) == Some(sku)
            && (at.translation.vector - p.translation.vector).norm() < SLOT_FILLED_WITHIN
    })
}

/// Every slot of every kit tray in the state: (tray, slot name, SKU, world pose).
pub fn slots(state: &WorldState) -> Vec<(String, String, String, Isometry3<f64>)> {
    let ws = &state.workstation;
    let mut out = Vec::new();
    for (name, o) in &ws.objects {
        let Some(sku) = &o.sku else { continue };
        let Some(design) = ws.kit_designs.values().find(|d| &d.kit_tray_sku == sku) else {
            continue;
        };
        let Some(tray_pose) = state.poses.get(name) else {
            continue;
        };
        for p in &design.parts {
            out.push((
                name.clone(),
                p.name.clone(),
                p.sku.clone(),
                tray_pose * p.pose,
            ));
        }
    }
    out
}

/// Run a vision action's primitives, binding each result into its SystemConstant and each
/// located pose into the world model.
pub async fn run_vision_action(
    io: &mut CellIo<'_>,
    state: &mut WorldState,
    steps: &[VisionStep],
    binding: &Binding,
) -> Result<(), ExecError> {
    for step in steps {
        let args: Vec<String> = step.args.iter().map(|a| text(state, a, binding)).collect();
        let value = primitive(io, state, step.primitive, &args).await?;
        if let Some(c) = &step.bind {
            store(io.model, c, &value).await?;
            state.constants.insert(c.clone(), value);
        }
    }
    Ok(())
}

async fn store(model: &WorldModel, name: &str, v: &ConstantValue) -> Result<(), ExecError> {
    let (value, object, sensed_at) = match v {
        ConstantValue::Pose {
            pose,
            located_for,
            sensed_at,
            ..
        } => (pose_text(pose), located_for.clone(), *sensed_at),
        ConstantValue::Boolean(b) => (b.to_string(), None, 0.0),
        ConstantValue::Check {
            passed,
            of_object,
            sensed_at,
        } => (passed.to_string(), Some(of_object.clone()), *sensed_at),
        ConstantValue::Number(n) => (n.to_string(), None, 0.0),
        ConstantValue::Text(t) => (t.clone(), None, 0.0),
        ConstantValue::Unset => return Ok(()),
    };
    model
        .store_constant(&StoredConstant {
            name: name.to_string(),
            value,
            object,
            sensed_at,
        })
        .await?;
    Ok(())
}

/// One vision primitive.
async fn primitive(
    io: &mut CellIo<'_>,
    state: &mut WorldState,
    p: VisionPrimitive,
    args: &[String],
) -> Result<ConstantValue, ExecError> {
    let first = args.first().cloned().unwrap_or_default();
    let not_found = || ExecError::NotFound {
        primitive: p.to_string(),
        args: args.join(", "),
    };
    let root = state.workstation.name.clone();
    let located = |name: String, pose: Isometry3<f64>, at: f64, for_: String| ConstantValue::Pose {
        pose,
        located_for: Some(for_),
        of_object: Some(name),
        sensed_at: at,
    };
    match p {
        VisionPrimitive::LocateObject
        | VisionPrimitive::LocateSku
        | VisionPrimitive::LocateClass => {
            // A kit is seen as the kit tray it occupies.
            let seen_as = state
                .occupies
                .get(&first)
                .and_then(|v| v.first())
                .cloned()
                .unwrap_or(first.clone());
            let target = match p {
                VisionPrimitive::LocateObject => Target::Name(seen_as),
                VisionPrimitive::LocateSku => Target::Sku(first.clone()),
                _ => Target::ClassName(first.clone()),
            };
            let (name, pose, at) = locate(io.vision, state, target)
                .await?
                .ok_or_else(not_found)?;
            io.model.late_bind(&name, &root, &pose, at).await?;
            state.poses.insert(name.clone(), pose);
            Ok(located(name, pose, at, first))
        }
        VisionPrimitive::LocateSlot => {
            let (kit, sku) = (first.clone(), args.get(1).cloned().unwrap_or_default());
            let tray = state
                .occupies
                .get(&kit)
                .and_then(|v| v.first())
                .cloned()
                .unwrap_or(kit.clone());
            let (_, tray_pose, at) = locate(io.vision, state, Target::Name(tray.clone()))
                .await?
                .ok_or_else(not_found)?;
            io.model.late_bind(&tray, &root, &tray_pose, at).await?;
            state.poses.insert(tray.clone(), tray_pose);
            let free = slots(state)
                .into_iter()
                .find(|(t, _, s, at)| *t == tray && *s == sku && !filled(state, at));
            let (_, _, _, pose) = free.ok_or_else(not_found)?;
            Ok(ConstantValue::Pose {
                pose,
                located_for: Some(kit),
                of_object: None,
                sensed_at: at,
            })
        }
        VisionPrimitive::CheckQuality => {
            let r = ask(
                io.vision,
                Query::QualityCheck(msg::QualityCheck {
                    object: first.clone(),
                }),
            )
            .await?;
            Ok(checked_of(&r, first))
        }
        VisionPrimitive::CheckOrientation => {
            let r = ask(
                io.vision,
                Query::OrientationCheck(msg::OrientationCheck {
                    object: first.clone(),
                    ..Default::default()
                }),
            )
            .await?;
            Ok(checked_of(&r, first))
        }
        VisionPrimitive::InContact => {
            let r = ask(
                io.vision,
                Query::InContactWith(msg::InContactWith { object: first }),
            )
            .await?;
            let other = args.get(1).cloned().unwrap_or_default();
            Ok(ConstantValue::Boolean(
                r.objects.iter().any(|o| o.name == other),
            ))
        }
    }
}

/// A check's outcome as a SystemConstant value, remembering which object was checked.
fn checked_of(reply: &msg::VisionReply, object: String) -> ConstantValue {
    ConstantValue::Check {
        passed: reply.check.as_ref().is_some_and(|c| c.passed),
        of_object: object,
        sensed_at: reply.timestamp_ms as f64 / 1000.0,
    }
}

/// Whether some detected part lies at a slot pose.
fn filled(state: &WorldState, slot: &Isometry3<f64>) -> bool {
    let at = Point3::from(slot.translation.vector);
    state.detected.iter().any(|n| {
        state
            .class_of(n)
            .is_some_and(|c| *c == ontology::workstation::ObjectClass::Part)
            && state
                .poses
                .get(n)
                .is_some_and(|p| (p.translation.vector - at.coords).norm() < SLOT_FILLED_WITHIN)
    })
}
