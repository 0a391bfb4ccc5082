//! The searched space: parameter ranges in their document order, and the strategy template and
//! space a SearchSpec validates into.

use super::*;

/// Most strategies one search space may hold.
pub const MAX_STRATEGIES: usize = 100_000;

/// One searched parameter: `{"min": .., "max": .., "step": ..}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RangeDoc {
    /// First value.
    pub min: f64,
    /// Last value (inclusive when on the lattice).
    pub max: f64,
    /// Spacing.
    pub step: f64,
}

/// The strategy space: parameter name to range, in the document's order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpaceDoc(pub Vec<(String, RangeDoc)>);

impl Serialize for SpaceDoc {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

impl<'de> Deserialize<'de> for SpaceDoc {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let entry = |before: &[(String, RangeDoc)], name: String, range| {
            if before.iter().any(|(n, _)| *n == name) {
                return Err(format!("duplicate parameter `{name}`"));
            }
            Ok((name, range))
        };
        ordered_entries(deserializer, "an object of parameter ranges", entry).map(SpaceDoc)
    }
}

/// Reads a JSON object as its entries in the document's order (which a map type would lose), each
/// made an item by `entry` from the items before it, its name and its value, or refused with a
/// message.
pub(super) fn ordered_entries<'de, D, V, T>(
    deserializer: D,
    expecting: &'static str,
    entry: impl Fn(&[T], String, V) -> Result<T, String>,
) -> Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct Entries<F, V, T> {
        expecting: &'static str,
        entry: F,
        types: std::marker::PhantomData<fn(V) -> T>,
    }
    impl<'de, F, V, T> serde::de::Visitor<'de> for Entries<F, V, T>
    where
        F: Fn(&[T], String, V) -> Result<T, String>,
        V: Deserialize<'de>,
    {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(self.expecting)
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Vec<T>, A::Error> {
            let mut out = Vec::new();
            while let Some((name, value)) = map.next_entry::<String, V>()? {
                let item = (self.entry)(&out, name, value).map_err(serde::de::Error::custom)?;
                out.push(item);
            }
            Ok(out)
        }
    }
    deserializer.deserialize_map(Entries { expecting, entry, types: std::marker::PhantomData })
}

impl SearchSpecDoc {
    /// Warnings for a searched angular rate beyond one turn a second (likely degrees per second).
    pub(super) fn space_warnings(&self) -> Vec<crate::FieldError> {
        let mut out = Vec::new();
        for (name, r) in self.space.0.iter().filter(|(name, _)| name.as_str() == "theta_dot") {
            for (end, v) in [("min", r.min), ("max", r.max)] {
                if v.abs() > crate::PLAUSIBLE_RATE {
                    out.push(crate::FieldError {
                        pointer: format!("/space/{name}/{end}"),
                        message: format!(
                            "{v} rad/s is {:.1} turns a second: the API takes rad/s ({v} deg/s would be {:.4} rad/s)",
                            v.abs() / std::f64::consts::TAU,
                            v.to_radians()
                        ),
                    });
                }
            }
        }
        out
    }

    /// Refuses a space whose slowest strategy moves the hand for longer than [`MAX_MOTION_SECONDS`],
    /// naming the searched parameter that makes it slow (or the fixed one).
    pub(super) fn check_durations(&self, template: &MotionTemplate, space: &Space, errors: &mut Errors) {
        let slowest = (0..space.len())
            .filter_map(|i| template.instantiate(&space.params(i)).ok())
            .map(|m| m.end_time())
            .fold(0.0_f64, f64::max);
        if slowest <= MAX_MOTION_SECONDS {
            return;
        }
        let searched = |p: Param| space.dims.iter().any(|d| d.param == p);
        let pointer = match self.motion.kind {
            MotionKind::Chuck if searched(Param::LDot) => "/space/l_dot/max",
            MotionKind::Chuck if searched(Param::L0) => "/space/l0/max",
            MotionKind::Chuck => "/motion/l_dot",
            MotionKind::Linear if searched(Param::SpeedScale) => "/space/speed_scale/min",
            MotionKind::Linear if searched(Param::Approach) => "/space/approach/max",
            MotionKind::Linear => "/motion/duration",
        };
        errors.push(pointer, format!("the slowest strategy {}", crate::scenario::too_long(slowest)));
    }

    pub(super) fn space(&self, errors: &mut Errors) -> Option<Space> {
        if self.space.0.is_empty() {
            errors.push("/space", "needs at least one parameter");
            return None;
        }
        let mut dims = Vec::new();
        let mut ok = true;
        for (name, r) in &self.space.0 {
            let at = format!("/space/{}", name.replace('~', "~0").replace('/', "~1"));
            let Some(param) = Param::from_name(name) else {
                errors.push(at, "is not a searchable parameter (l0, l_dot, theta_dot, l_final, speed_scale, approach)");
                ok = false;
                continue;
            };
            let fits = match self.motion.kind {
                MotionKind::Chuck => param.is_chuck(),
                MotionKind::Linear => !param.is_chuck(),
            };
            if !fits {
                errors.push(
                    at,
                    format!("is not a parameter of a {} motion", if param.is_chuck() { "linear" } else { "chuck" }),
                );
                ok = false;
                continue;
            }
            let finite = [r.min, r.max, r.step].iter().all(|v| v.is_finite() && v.abs() <= 1e3);
            if !finite {
                errors.push(at, "min, max and step must be finite numbers within [-1000, 1000]");
                ok = false;
                continue;
            }
            match Dimension::new(param, r.min, r.max, r.step) {
                Some(d) if d.count <= 10_000 => dims.push(d),
                Some(_) => {
                    errors.push(format!("{at}/step"), "makes more than 10000 values");
                    ok = false;
                }
                None => {
                    errors.push(at, "needs min <= max and step > 0");
                    ok = false;
                }
            }
        }
        let space = Space { dims };
        if ok
            && space.dims.iter().try_fold(1usize, |acc, d| acc.checked_mul(d.count)).is_none_or(|n| n > MAX_STRATEGIES)
        {
            errors.push("/space", format!("holds more than {MAX_STRATEGIES} strategies"));
            return None;
        }
        ok.then_some(space)
    }

    pub(super) fn template(
        &self,
        shape: Option<&Shape>,
        finger_radius: Option<f64>,
        space: Option<&Space>,
        errors: &mut Errors,
    ) -> Option<MotionTemplate> {
        let m = &self.motion;
        let searched = |p: Param| space.is_some_and(|s| s.dims.iter().any(|d| d.param == p));
        let fixed = |name: &str, p: Param, value: Option<f64>, errors: &mut Errors| -> Option<Option<f64>> {
            match value {
                Some(_) if searched(p) => {
                    errors
                        .push(format!("/motion/{name}"), format!("is searched in /space/{name}: give it in one place"));
                    None
                }
                Some(v) if !v.is_finite() => {
                    errors.push(format!("/motion/{name}"), "must be a finite number");
                    None
                }
                Some(v) => Some(Some(v)),
                None if searched(p) => Some(None),
                None => Some(None),
            }
        };
        match m.kind {
            MotionKind::Chuck => {
                let n = match m.fingers {
                    FingerList::Count(n) if (1..=MAX_FINGERS as u64).contains(&n) => Some(n as usize),
                    _ => {
                        errors.push("/motion/fingers", format!("must be a whole number in [1, {MAX_FINGERS}]"));
                        None
                    }
                };
                let l0 = fixed("l0", Param::L0, m.l0, errors);
                let l_dot = fixed("l_dot", Param::LDot, m.l_dot, errors);
                let theta_dot = fixed("theta_dot", Param::ThetaDot, m.theta_dot, errors);
                let l_final = fixed("l_final", Param::LFinal, m.l_final, errors);
                for (name, p, v) in
                    [("l0", Param::L0, &l0), ("l_dot", Param::LDot, &l_dot), ("theta_dot", Param::ThetaDot, &theta_dot)]
                {
                    if matches!(v, Some(None)) && !searched(p) {
                        errors.push(format!("/motion/{name}"), "is required: fix it here or search it in /space");
                    }
                }
                let default_final = match (shape, finger_radius) {
                    (Some(Shape::Disc { radius }), Some(rf)) => Some(radius + rf),
                    (Some(Shape::Polygon(_)), Some(rf)) => Some(rf),
                    _ => None,
                };
                let theta0 = match (&m.theta0, n) {
                    (Some(t), Some(n)) if t.len() == n && t.iter().all(|a| a.is_finite()) => Some(t.clone()),
                    (Some(_), Some(n)) => {
                        errors.push("/motion/theta0", format!("needs {n} finite angles"));
                        None
                    }
                    (None, Some(n)) => Some(Chuck::default_angles(n)),
                    _ => None,
                };
                Some(MotionTemplate::Chuck {
                    theta0: theta0?,
                    l0: l0?,
                    l_dot: l_dot?,
                    theta_dot: theta_dot?,
                    l_final: l_final?.or(default_final)?,
                })
            }
            MotionKind::Linear => {
                let fingers = match &m.fingers {
                    FingerList::List(list) if (1..=MAX_FINGERS).contains(&list.len()) => {
                        let ok = list.iter().all(|f| f.start.iter().chain(&f.velocity).all(|v| v.is_finite()));
                        if !ok {
                            errors.push("/motion/fingers", "every start and velocity must be finite");
                        }
                        ok.then(|| {
                            list.iter()
                                .map(|f| LinearFinger {
                                    start: Vec2::new(f.start[0], f.start[1]),
                                    velocity: Vec2::new(f.velocity[0], f.velocity[1]),
                                })
                                .collect::<Vec<_>>()
                        })
                    }
                    _ => {
                        errors.push("/motion/fingers", format!("needs 1 to {MAX_FINGERS} fingers"));
                        None
                    }
                };
                let duration = errors
                    .required("/motion/duration", m.duration, "for a linear motion")
                    .and_then(|d| errors.within("/motion/duration", d, 1e-6, MAX_MOTION_SECONDS));
                let speed_scale = fixed("speed_scale", Param::SpeedScale, m.speed_scale, errors);
                let approach = fixed("approach", Param::Approach, m.approach, errors);
                Some(MotionTemplate::Linear {
                    fingers: fingers?,
                    duration: duration?,
                    speed_scale: speed_scale?,
                    approach: approach?,
                })
            }
        }
    }
}
