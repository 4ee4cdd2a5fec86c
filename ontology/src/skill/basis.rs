//! The basis set: the only vocabulary compiled into kitfleet. Every skill document composes
//! these primitives; adding a skill never adds a variant here.

use std::fmt;

/// Declares a closed vocabulary whose spelling in documents is fixed.
macro_rules! vocabulary {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident => $text:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum $name {
            $($(#[$vdoc])* $variant),+
        }

        impl $name {
            /// Every term, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The term as written in skill documents.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $text),+
                }
            }

            /// The term for a document's spelling, if it is in the basis set.
            pub fn from_name(s: &str) -> Option<Self> {
                match s {
                    $($text => Some($name::$variant),)+
                    _ => None,
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

vocabulary! {
    /// The type of the value a SystemConstant holds.
    ValueType {
        /// A 6-DOF pose.
        Pose => "Pose",
        /// A 3-D point.
        Point => "Point",
        /// True or false.
        Boolean => "Boolean",
        /// A whole number.
        Integer => "Integer",
        /// A real number.
        Real => "Real",
        /// Text.
        String => "String",
    }
}

vocabulary! {
    /// The unit a numeric SystemConstant's value is written in.
    Unit {
        /// Metres.
        Metre => "m",
        /// Millimetres.
        Millimetre => "mm",
        /// Radians.
        Radian => "rad",
        /// Milliradians.
        Milliradian => "mrad",
    }
}

/// What a unit measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// A length; SI unit the metre.
    Length,
    /// A plane angle; SI unit the radian.
    Angle,
}

impl Unit {
    /// What the unit measures.
    pub fn dimension(self) -> Dimension {
        match self {
            Unit::Metre | Unit::Millimetre => Dimension::Length,
            Unit::Radian | Unit::Milliradian => Dimension::Angle,
        }
    }

    /// A value in this unit, in SI units (metres or radians).
    pub fn to_si(self, value: f64) -> f64 {
        match self {
            Unit::Metre | Unit::Radian => value,
            Unit::Millimetre | Unit::Milliradian => value / 1000.0,
        }
    }
}

vocabulary! {
    /// The eight RCC-8 relations of region `a` to region `b`: the one enum that SOAP's state
    /// relations, skill documents and the cells' measurements all use.
    Rcc8 {
        /// Disconnected: the regions are further apart than the tolerance.
        Dc => "DC",
        /// Externally connected: the boundaries touch (gap or overlap within the tolerance).
        Ec => "EC",
        /// Partially overlapping.
        Po => "PO",
        /// Equal (within the tolerance).
        Eq => "EQ",
        /// `a` is a tangential proper part of `b`: inside, touching `b`'s boundary.
        Tpp => "TPP",
        /// `a` is a non-tangential proper part of `b`: inside, clear of `b`'s boundary.
        Ntpp => "NTPP",
        /// `b` is a tangential proper part of `a`.
        Tppi => "TPPi",
        /// `b` is a non-tangential proper part of `a`.
        Ntppi => "NTPPi",
    }
}

impl Rcc8 {
    /// The relation of `b` to `a`, given this relation of `a` to `b`.
    pub fn inverse(self) -> Rcc8 {
        match self {
            Rcc8::Tpp => Rcc8::Tppi,
            Rcc8::Ntpp => Rcc8::Ntppi,
            Rcc8::Tppi => Rcc8::Tpp,
            Rcc8::Ntppi => Rcc8::Ntpp,
            other => other,
        }
    }

    /// Whether `a` lies within `b` (TPP, NTPP or EQ).
    pub fn is_part_of(self) -> bool {
        matches!(self, Rcc8::Tpp | Rcc8::Ntpp | Rcc8::Eq)
    }

    /// Whether the interiors overlap (every relation but DC and EC).
    pub fn overlaps(self) -> bool {
        !matches!(self, Rcc8::Dc | Rcc8::Ec)
    }
}

vocabulary! {
    /// The plane on which an RCC-8 relation is evaluated (the paper's 3-D extension).
    Plane {
        /// The x-y plane.
        Xy => "xy",
        /// The x-z plane.
        Xz => "xz",
        /// The y-z plane.
        Yz => "yz",
    }
}

vocabulary! {
    /// An axis for a cardinal direction relation.
    Axis {
        /// x.
        X => "x",
        /// y.
        Y => "y",
        /// z.
        Z => "z",
    }
}

impl Plane {
    /// The three planes, in the order a measured relation holds them.
    pub const XY_XZ_YZ: [Plane; 3] = [Plane::Xy, Plane::Xz, Plane::Yz];

    /// The world axes (0 = x, 1 = y, 2 = z) spanning this plane.
    pub fn axes(self) -> [usize; 2] {
        match self {
            Plane::Xy => [0, 1],
            Plane::Xz => [0, 2],
            Plane::Yz => [1, 2],
        }
    }

    /// The name the paper and the cells' events use, e.g. `x-y`.
    pub fn paper_name(self) -> &'static str {
        match self {
            Plane::Xy => "x-y",
            Plane::Xz => "x-z",
            Plane::Yz => "y-z",
        }
    }
}

impl Axis {
    /// The three axes, in coordinate order.
    pub const XYZ: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The coordinate index (0 = x, 1 = y, 2 = z).
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// SOAP's prefix letter, the `X` of `X-EC`.
    pub fn letter(self) -> &'static str {
        match self {
            Axis::X => "X",
            Axis::Y => "Y",
            Axis::Z => "Z",
        }
    }
}

vocabulary! {
    /// The sign of a cardinal direction: the first object lies on the + or - side of the second.
    Sign {
        /// Greater coordinate.
        Plus => "+",
        /// Smaller coordinate.
        Minus => "-",
    }
}

vocabulary! {
    /// How a recursive ISR joins its operands (Figure 10).
    JoinType {
        /// Each operand's result list is the first argument of the operand before it.
        Parameter => "PARAMETER",
        /// All operands hold.
        And => "AND",
        /// Some operand holds.
        Or => "OR",
    }
}

vocabulary! {
    /// Observations the vision system answers directly.
    Observable {
        /// The object's SKU is the given SKU.
        MatchSku => "MatchSKU",
        /// The object is seen in the cell.
        IsPresent => "IsPresent",
        /// The object passes its quality check.
        QualityOk => "QualityOk",
        /// The object lies upside down.
        IsFlipped => "IsFlipped",
    }
}

vocabulary! {
    /// Functional predicates: tests and updates over fluents (section 2).
    FunctionalPredicate {
        /// `=` test.
        EqualTo => "equal-to",
        /// `>` test.
        GreaterThan => "greater-than",
        /// `<` test.
        LessThan => "less-than",
        /// Assignment.
        SetValue => "set-value",
        /// Increment.
        Increase => "increase",
        /// Decrement.
        Decrease => "decrease",
    }
}

vocabulary! {
    /// Vision primitives a VisionAction sequences.
    VisionPrimitive {
        /// Locate a named object; yields its pose.
        LocateObject => "locate-object",
        /// Locate some object of a SKU; yields its pose.
        LocateSku => "locate-sku",
        /// Locate some object of an ontology class, given by name; yields its pose.
        LocateClass => "locate-class",
        /// Locate the kit's free slot for a SKU; yields its pose.
        LocateSlot => "locate-slot",
        /// Check an object's quality; yields whether it passed.
        CheckQuality => "check-quality",
        /// Check an object's orientation; yields whether it is upright.
        CheckOrientation => "check-orientation",
        /// Check whether two objects touch.
        InContact => "in-contact",
    }
}

vocabulary! {
    /// The CRCL commands (CRCLCommands.xsd), by element name without `Type`.
    CrclCommand {
        /// `InitCanon`.
        InitCanon => "InitCanon",
        /// `EndCanon`.
        EndCanon => "EndCanon",
        /// `MoveTo`.
        MoveTo => "MoveTo",
        /// `MoveThroughTo`.
        MoveThroughTo => "MoveThroughTo",
        /// `MoveScrew`.
        MoveScrew => "MoveScrew",
        /// `Dwell`.
        Dwell => "Dwell",
        /// `Message`.
        Message => "Message",
        /// `ActuateJoints`.
        ActuateJoints => "ActuateJoints",
        /// `StopMotion`.
        StopMotion => "StopMotion",
        /// `OpenToolChanger`.
        OpenToolChanger => "OpenToolChanger",
        /// `CloseToolChanger`.
        CloseToolChanger => "CloseToolChanger",
        /// `SetEndEffector`: 0 closes, 1 opens (the paper's OpenGripper is SetEndEffector 1).
        SetEndEffector => "SetEndEffector",
        /// `SetEndEffectorParameters`.
        SetEndEffectorParameters => "SetEndEffectorParameters",
        /// `SetTransSpeed`.
        SetTransSpeed => "SetTransSpeed",
        /// `SetTransAccel`.
        SetTransAccel => "SetTransAccel",
        /// `SetRotSpeed`.
        SetRotSpeed => "SetRotSpeed",
        /// `SetRotAccel`.
        SetRotAccel => "SetRotAccel",
        /// `SetLengthUnits`.
        SetLengthUnits => "SetLengthUnits",
        /// `SetAngleUnits`.
        SetAngleUnits => "SetAngleUnits",
        /// `SetForceUnits`.
        SetForceUnits => "SetForceUnits",
        /// `SetTorqueUnits`.
        SetTorqueUnits => "SetTorqueUnits",
        /// `SetEndPoseTolerance`.
        SetEndPoseTolerance => "SetEndPoseTolerance",
        /// `SetIntermediatePoseTolerance`.
        SetIntermediatePoseTolerance => "SetIntermediatePoseTolerance",
        /// `SetMotionCoordination`.
        SetMotionCoordination => "SetMotionCoordination",
        /// `ConfigureJointReports`.
        ConfigureJointReports => "ConfigureJointReports",
        /// `GetStatus`.
        GetStatus => "GetStatus",
        /// `EnableGripper`.
        EnableGripper => "EnableGripper",
        /// `DisableGripper`.
        DisableGripper => "DisableGripper",
        /// `EnableSensor`.
        EnableSensor => "EnableSensor",
        /// `DisableSensor`.
        DisableSensor => "DisableSensor",
        /// `RunProgram`.
        RunProgram => "RunProgram",
        /// `SetRobotParameters`.
        SetRobotParameters => "SetRobotParameters",
        /// `EnableRobotParameterStatus`.
        EnableRobotParameterStatus => "EnableRobotParameterStatus",
        /// `DisableRobotParameterStatus`.
        DisableRobotParameterStatus => "DisableRobotParameterStatus",
    }
}

/// What kind of value a primitive's argument must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArgKind {
    /// An object of this ontology type (or a subtype), given as an action parameter.
    Object(&'static str),
    /// A pose: a Pose/Point SystemConstant, or an object parameter (the object's pose).
    Pose,
    /// A number literal or a numeric SystemConstant.
    Number,
    /// A text literal or a String SystemConstant.
    Text,
}

/// The arguments a primitive takes: required kinds in order, then any number of `rest`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arity {
    /// Kinds of the required arguments, in order.
    pub required: &'static [ArgKind],
    /// The kind of any further arguments, if more are allowed.
    pub rest: Option<ArgKind>,
}

impl Arity {
    /// Whether `n` arguments fit.
    pub fn accepts(&self, n: usize) -> bool {
        n == self.required.len() || (self.rest.is_some() && n > self.required.len())
    }

    /// The expected count, for error messages.
    pub fn describe(&self) -> String {
        match self.rest {
            Some(_) => format!("at least {}", self.required.len()),
            None => self.required.len().to_string(),
        }
    }

    /// The kind of argument number `i`.
    pub fn kind(&self, i: usize) -> Option<ArgKind> {
        self.required.get(i).copied().or(self.rest)
    }
}

const fn fixed(required: &'static [ArgKind]) -> Arity {
    Arity {
        required,
        rest: None,
    }
}

const fn then(required: &'static [ArgKind], rest: ArgKind) -> Arity {
    Arity {
        required,
        rest: Some(rest),
    }
}

impl CrclCommand {
    /// Why a kitfleet cell does not execute this command in a skill, or `None` when it does.
    /// The executor (cell-agent's `bind_command`) matches the same list exhaustively.
    pub fn refusal(self) -> Option<&'static str> {
        use CrclCommand::*;
        match self {
            SetLengthUnits | SetAngleUnits | SetForceUnits | SetTorqueUnits => Some(
                "a cell speaks SI units to its controller; a skill that changed them would make \
                 every later pose and rate mean something else",
            ),
            ActuateJoints => Some(
                "joint targets belong to one robot's kinematics; a skill moves the tool to poses \
                 (MoveTo, MoveThroughTo) so that every cell can run it",
            ),
            MoveScrew => {
                Some("screw motions need an axis and a turn, which a template has no argument for")
            }
            RunProgram => {
                Some("a program is opaque to verification: write its commands in the skill")
            }
            GetStatus => Some(
                "the cell reads the controller's status itself around every command; as a \
                 command it would wait for a status that never names it",
            ),
            InitCanon
            | EndCanon
            | MoveTo
            | MoveThroughTo
            | Dwell
            | Message
            | StopMotion
            | OpenToolChanger
            | CloseToolChanger
            | SetEndEffector
            | SetEndEffectorParameters
            | SetTransSpeed
            | SetTransAccel
            | SetRotSpeed
            | SetRotAccel
            | SetEndPoseTolerance
            | SetIntermediatePoseTolerance
            | SetMotionCoordination
            | ConfigureJointReports
            | EnableGripper
            | DisableGripper
            | EnableSensor
            | DisableSensor
            | SetRobotParameters
            | EnableRobotParameterStatus
            | DisableRobotParameterStatus => None,
        }
    }

    /// The template arguments this command takes.
    pub fn arity(self) -> Arity {
        use ArgKind::*;
        use CrclCommand::*;
        match self {
            InitCanon | EndCanon | StopMotion | OpenToolChanger | CloseToolChanger | GetStatus => {
                fixed(&[])
            }
            MoveTo | MoveScrew => fixed(&[Pose]),
            MoveThroughTo => then(&[Pose], Pose),
            Dwell | SetEndEffector | SetTransSpeed | SetTransAccel | SetRotSpeed | SetRotAccel => {
                fixed(&[Number])
            }
            Message | SetLengthUnits | SetAngleUnits | SetForceUnits | SetTorqueUnits
            | RunProgram => fixed(&[Text]),
            SetEndPoseTolerance | SetIntermediatePoseTolerance => then(&[Number], Number),
            // Settings of these commands are free-form name/value text that CRCL itself types.
            ActuateJoints
            | SetEndEffectorParameters
            | SetMotionCoordination
            | ConfigureJointReports
            | EnableGripper
            | DisableGripper
            | EnableSensor
            | DisableSensor
            | SetRobotParameters
            | EnableRobotParameterStatus
            | DisableRobotParameterStatus => then(&[], Text),
        }
    }
}

impl VisionPrimitive {
    /// The arguments this primitive takes.
    pub fn arity(self) -> Arity {
        use ArgKind::*;
        use VisionPrimitive::*;
        match self {
            LocateObject | CheckQuality | CheckOrientation => fixed(&[Object("SolidObject")]),
            LocateSku => fixed(&[Object("StockKeepingUnit")]),
            LocateClass => fixed(&[Text]),
            LocateSlot => fixed(&[Object("Kit"), Object("StockKeepingUnit")]),
            InContact => fixed(&[Object("SolidObject"), Object("SolidObject")]),
        }
    }

    /// The type of the value it yields, which a bound SystemConstant must have.
    pub fn yields(self) -> ValueType {
        use VisionPrimitive::*;
        match self {
            LocateObject | LocateSku | LocateClass | LocateSlot => ValueType::Pose,
            CheckQuality | CheckOrientation | InContact => ValueType::Boolean,
        }
    }
}

impl Observable {
    /// The ontology types of the observable's arguments, in order.
    pub fn parameter_types(self) -> &'static [&'static str] {
        match self {
            Observable::MatchSku => &["SolidObject", "StockKeepingUnit"],
            Observable::IsPresent | Observable::QualityOk | Observable::IsFlipped => {
                &["SolidObject"]
            }
        }
    }
}

impl FunctionalPredicate {
    /// Whether this is a test (precondition) rather than an update (effect).
    pub fn is_test(self) -> bool {
        matches!(
            self,
            FunctionalPredicate::EqualTo
                | FunctionalPredicate::GreaterThan
                | FunctionalPredicate::LessThan
        )
    }
}
