//! Benchmark and test data, not planning API: generators of kitting families and of classic IPC
//! STRIPS domains (written from their standard definitions, random instances seeded), used by
//! `kitfleet bench planner --family` and the planner's tests (a dev-dependency there).

pub mod blocksworld;
pub mod childsnack;
pub mod depots;
pub mod gripper;
pub mod kitting_slots;
pub mod logistics;
pub mod miconic;
pub mod rng;
pub mod tied;

/// Which variant of the family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Pure STRIPS with negative preconditions (Fast Downward can run it).
    Strips,
    /// Numeric fluents as in NIST's kitting domain (ENHSP can run it).
    Numeric,
}

/// A problem family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// The project's own kitting family: each part tied to its kit (`part-for-kit`).
    Tied,
    /// Interchangeable parts per SKU, slot objects, √N kits and SKUs, two effectors.
    Slots,
    /// Interchangeable parts, 2√N random SKUs, six effectors and spare parts.
    Many,
    /// IPC Gripper (size: balls).
    Gripper,
    /// IPC Logistics (size: packages).
    Logistics,
    /// IPC Blocksworld (size: blocks).
    Blocksworld,
    /// IPC Depots (size: crates).
    Depots,
    /// IPC Miconic (size: passengers).
    Miconic,
    /// IPC Childsnack (size: children).
    Childsnack,
}

/// One generated instance.
#[derive(Debug, Clone)]
pub struct Instance {
    /// Its family.
    pub family: Family,
    /// The size parameter (parts, balls, packages, ...).
    pub size: usize,
    /// The variant, for the kitting families (classic domains are STRIPS).
    pub variant: Variant,
    /// Domain text.
    pub domain: String,
    /// Problem text.
    pub problem: String,
    /// The optimal plan length, when the family knows it in closed form.
    pub optimal_length: Option<usize>,
}

impl Family {
    /// Every family, in the bench's order.
    pub const ALL: [Family; 9] = [
        Family::Tied,
        Family::Slots,
        Family::Many,
        Family::Gripper,
        Family::Logistics,
        Family::Blocksworld,
        Family::Depots,
        Family::Miconic,
        Family::Childsnack,
    ];

    /// The family's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Family::Tied => "tied",
            Family::Slots => "slots",
            Family::Many => "many",
            Family::Gripper => "gripper",
            Family::Logistics => "logistics",
            Family::Blocksworld => "blocksworld",
            Family::Depots => "depots",
            Family::Miconic => "miconic",
            Family::Childsnack => "childsnack",
        }
    }

    /// The family called `name`.
    pub fn from_name(name: &str) -> Option<Family> {
        Family::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Whether it is a kitting family (sized in parts, with a numeric variant).
    pub fn is_kitting(self) -> bool {
        matches!(self, Family::Tied | Family::Slots | Family::Many)
    }

    /// The variants it comes in.
    pub fn variants(self) -> &'static [Variant] {
        if self.is_kitting() {
            &[Variant::Strips, Variant::Numeric]
        } else {
            &[Variant::Strips]
        }
    }

    /// Sizes the bench runs when none are given: issue 16's for the classic domains.
    pub fn default_sizes(self) -> &'static [usize] {
        match self {
            Family::Tied | Family::Slots | Family::Many => &[16, 64, 128, 256, 1024],
            Family::Gripper => &[10, 40, 100],
            Family::Logistics => &[8, 20, 40],
            Family::Blocksworld => &[12, 25, 40],
            Family::Depots => &[5, 10, 20],
            Family::Miconic => &[10, 30, 60],
            Family::Childsnack => &[6, 10, 15],
        }
    }

    /// Sizes small enough for tests.
    pub fn small_sizes(self) -> &'static [usize] {
        match self {
            Family::Tied | Family::Slots | Family::Many => &[4, 16],
            Family::Gripper => &[4],
            Family::Logistics => &[4],
            Family::Blocksworld => &[6],
            Family::Depots => &[3],
            Family::Miconic => &[4],
            Family::Childsnack => &[4],
        }
    }

    /// Generate one instance (`variant` is ignored by the classic domains).
    pub fn generate(self, variant: Variant, size: usize, seed: u64) -> Instance {
        let variant = if self.is_kitting() {
            variant
        } else {
            Variant::Strips
        };
        let mut optimal_length = None;
        let (domain, problem) = match self {
            Family::Tied => tied::generate(variant, size),
            Family::Slots | Family::Many => {
                let shape = if self == Family::Slots {
                    kitting_slots::Shape::interchangeable(size)
                } else {
                    kitting_slots::Shape::many(size)
                };
                optimal_length = shape.optimal_length();
                kitting_slots::generate(variant, shape, seed)
            }
            Family::Gripper => gripper::generate(size),
            Family::Logistics => logistics::generate(size, seed),
            Family::Blocksworld => blocksworld::generate(size, seed),
            Family::Depots => depots::generate(size, seed),
            Family::Miconic => miconic::generate(size, seed),
            Family::Childsnack => childsnack::generate(size, seed),
        };
        Instance {
            family: self,
            size,
            variant,
            domain,
            problem,
            optimal_length,
        }
    }
}
