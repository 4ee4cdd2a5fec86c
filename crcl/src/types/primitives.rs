//! DataPrimitives.xsd: points, vectors, poses, tolerances, rates, units, guards.
//!
//! Every struct derived from `DataThingType` carries the optional `name` so that a decoded
//! document re-encodes to an equivalent one; constructors leave it `None`.

/// A length unit (`LengthUnitEnumType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// `meter`, the SI default after InitCanon.
    #[default]
    Meter,
    /// `millimeter`.
    Millimeter,
    /// `inch`.
    Inch,
}

/// An angle unit (`AngleUnitEnumType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleUnit {
    /// `radian`, the SI default after InitCanon.
    #[default]
    Radian,
    /// `degree`.
    Degree,
}

/// A force unit (`ForceUnitEnumType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ForceUnit {
    /// `newton`.
    #[default]
    Newton,
    /// `pound` (pound-force).
    Pound,
    /// `ounce` (ounce-force).
    Ounce,
}

/// A torque unit (`TorqueUnitEnumType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TorqueUnit {
    /// `newtonMeter`.
    #[default]
    NewtonMeter,
    /// `footPound`.
    FootPound,
}

/// A Cartesian point (`PointType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Point {
    /// Optional `Name`.
    pub name: Option<String>,
    /// X coordinate, in current length units.
    pub x: f64,
    /// Y coordinate.
    pub y: f64,
    /// Z coordinate.
    pub z: f64,
}

impl Point {
    /// A point without a name.
    pub fn new(x: f64, y: f64, z: f64) -> Self {
        Point {
            name: None,
            x,
            y,
            z,
        }
    }
}

/// A direction or free vector (`VectorType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Vector {
    /// Optional `Name`.
    pub name: Option<String>,
    /// I component.
    pub i: f64,
    /// J component.
    pub j: f64,
    /// K component.
    pub k: f64,
}

impl Vector {
    /// A vector without a name.
    pub fn new(i: f64, j: f64, k: f64) -> Self {
        Vector {
            name: None,
            i,
            j,
            k,
        }
    }
}

/// A pose: origin plus X and Z axes (`PoseType`, or `PoseAndSetType` when `set` is present).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Pose {
    /// Optional `Name`.
    pub name: Option<String>,
    /// Origin of the frame.
    pub point: Point,
    /// Unit X axis of the frame.
    pub x_axis: Vector,
    /// Unit Z axis of the frame.
    pub z_axis: Vector,
    /// Per-waypoint overrides; present means the element is written as `PoseAndSetType`.
    pub set: Option<Box<PoseSettings>>,
}

impl Pose {
    /// A plain pose without a name or overrides.
    pub fn new(point: Point, x_axis: Vector, z_axis: Vector) -> Self {
        Pose {
            name: None,
            point,
            x_axis,
            z_axis,
            set: None,
        }
    }
}

/// The extra elements of `PoseAndSetType`, which temporarily override the set values.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseSettings {
    /// `Coordinated`: translation and rotation finish together.
    pub coordinated: bool,
    /// `TransSpeed` override.
    pub trans_speed: Option<Rate>,
    /// `RotSpeed` override.
    pub rot_speed: Option<Rate>,
    /// `TransAccel` override.
    pub trans_accel: Option<Rate>,
    /// `RotAccel` override.
    pub rot_accel: Option<Rate>,
    /// `Tolerance` override.
    pub tolerance: Option<PoseTolerance>,
}

/// Linear and angular velocity (`TwistType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Twist {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `LinearVelocity`, length units per second.
    pub linear_velocity: Vector,
    /// `AngularVelocity`, angle units per second.
    pub angular_velocity: Vector,
}

/// Force and moment (`WrenchType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Wrench {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `Force`, in current force units.
    pub force: Vector,
    /// `Moment`, in current torque units.
    pub moment: Vector,
}

/// How close a pose must be reached (`PoseToleranceType`); axis tolerances are angles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseTolerance {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `XPointTolerance`, length.
    pub x_point_tolerance: Option<f64>,
    /// `YPointTolerance`, length.
    pub y_point_tolerance: Option<f64>,
    /// `ZPointTolerance`, length.
    pub z_point_tolerance: Option<f64>,
    /// `XAxisTolerance`, angle.
    pub x_axis_tolerance: Option<f64>,
    /// `ZAxisTolerance`, angle.
    pub z_axis_tolerance: Option<f64>,
}

/// A name/value pair (`ParameterSettingType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParameterSetting {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `ParameterName`.
    pub parameter_name: String,
    /// `ParameterValue`.
    pub parameter_value: String,
}

impl ParameterSetting {
    /// A setting without a name.
    pub fn new(parameter_name: impl Into<String>, parameter_value: impl Into<String>) -> Self {
        ParameterSetting {
            name: None,
            parameter_name: parameter_name.into(),
            parameter_value: parameter_value.into(),
        }
    }
}

/// An absolute speed or acceleration (`Trans/Rot Speed/Accel AbsoluteType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AbsoluteRate {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `Setting`, in current length or angle units per second (squared for accelerations).
    pub setting: f64,
}

/// A fraction of the robot's maximum speed or acceleration (`... RelativeType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RelativeRate {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `Fraction`, 0 to 1.
    pub fraction: f64,
}

/// A speed or acceleration, absolute or relative; the element it sits in says which quantity.
#[derive(Debug, Clone, PartialEq)]
pub enum Rate {
    /// `...AbsoluteType`.
    Absolute(AbsoluteRate),
    /// `...RelativeType`.
    Relative(RelativeRate),
}

impl Rate {
    /// An absolute rate without a name.
    pub fn absolute(setting: f64) -> Self {
        Rate::Absolute(AbsoluteRate {
            name: None,
            setting,
        })
    }

    /// A relative rate without a name.
    pub fn relative(fraction: f64) -> Self {
        Rate::Relative(RelativeRate {
            name: None,
            fraction,
        })
    }
}

/// Tolerance for one joint (`JointPositionToleranceSettingType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointPositionToleranceSetting {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `JointNumber`.
    pub joint_number: i32,
    /// `JointPositionTolerance`.
    pub joint_position_tolerance: f64,
}

/// Tolerances for several joints (`JointPositionsTolerancesType`, at least one `Setting`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointPositionsTolerances {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `Setting` elements.
    pub settings: Vec<JointPositionToleranceSetting>,
}

/// What a guard compares against (`GuardLimitEnumType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GuardLimit {
    /// `OVER_MAX`.
    #[default]
    OverMax,
    /// `UNDER_MIN`.
    UnderMin,
    /// `INCREASE_OVER_LIMIT`.
    IncreaseOverLimit,
    /// `DECREASE_BEYOND_LIMIT`.
    DecreaseBeyondLimit,
}

/// A sensor guard that aborts a command (`GuardType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Guard {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `SensorID`.
    pub sensor_id: String,
    /// `SubField`.
    pub sub_field: Option<String>,
    /// `LimitType`.
    pub limit_type: GuardLimit,
    /// `LimitValue`.
    pub limit_value: f64,
    /// `RecheckTimeMicroSeconds`.
    pub recheck_time_micro_seconds: Option<i64>,
    /// `CheckCount`.
    pub check_count: Option<i64>,
    /// `LastCheckTime`, ms since 1970.
    pub last_check_time: Option<i64>,
    /// `LastCheckValue`.
    pub last_check_value: Option<f64>,
    /// `RequireTrigger`.
    pub require_trigger: Option<bool>,
    /// `ErrorOnTrigger`.
    pub error_on_trigger: Option<bool>,
}
