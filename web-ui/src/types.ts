// The documents of the grasplab API, written by hand after api/openapi.json (which `grasplab openapi`
// regenerates) and docs/formats/. All quantities SI. The Rust test tests/integration/dashboard_types.rs
// holds each interface to the OpenAPI components it mirrors (its MIRRORS table): every field is a
// property of them, every property they require is a field.

export type Point = [number, number];

export type JobStatus = 'queued' | 'running' | 'completed' | 'failed' | 'cancelled';

export interface Page<T> {
  items: T[];
  total: number;
  offset: number;
  limit: number;
}

export interface FieldError {
  pointer: string;
  message: string;
}

export interface Problem {
  type?: string;
  title: string;
  status: number;
  detail: string;
  errors?: FieldError[];
}

export type ObjectSpec =
  | { shape: 'disc'; radius: number }
  | { shape: 'rectangle'; width: number; height: number }
  | { shape: 'polygon'; vertices: Point[] };

export type MotionSpec =
  | {
      kind: 'chuck';
      fingers: number;
      l0?: number;
      l_dot?: number;
      theta_dot?: number;
      l_final?: number;
      theta0?: number[];
    }
  | { kind: 'linear'; fingers: { start: Point; velocity: Point }[]; duration?: number; speed_scale?: number };

/** `fingers`: disc fingertips of radius r_F, Coulomb friction mu_c (one, or one per finger; default 0) and a free label. */
export interface FingersSpec {
  radius: number;
  friction?: number | number[];
  tip?: string;
}

export interface HandSpec {
  fingers: FingersSpec;
  motion: MotionSpec;
}

/** How the floor's normal force is spread under the part: feet are [x, y, w] in the object frame (m). */
export type PressureSpec = { kind: 'uniform' } | { kind: 'points'; points: [number, number, number][] };

/** `support`: floor friction and load (these scale forces only) and the pressure (which moves the centre of friction). */
export interface SupportSpec {
  mu?: number;
  mass?: number;
  gravity?: number;
  pressure?: PressureSpec;
}

export type ErrorRegionSpec =
  | { shape: 'disc'; center: Point; radius: number }
  | { shape: 'polygon'; vertices: Point[] }
  | { shape: 'box'; x: Point; y: Point; theta?: Point };

export interface Range {
  min: number;
  max: number;
  step: number;
}

export type SpaceSpec = Record<string, Range>;

export interface Stored<S> {
  id: string;
  name: string;
  spec: S;
  created_at: string;
}

/** How a part's outline was made from its drawing (`POST /api/objects` with an SVG or DXF body). */
export interface OutlineReport {
  hausdorff: number;
  tolerance: number;
  vertices: number;
  holes: number;
  area: number;
  units: string;
  origin: Point;
}

/** `POST /api/objects/preview`: the object a drawing would store, and the outline it simplifies. */
export interface PartPreview {
  object: ObjectSpec;
  outline: OutlineReport;
  flattened: Point[];
}

export interface Progress {
  done: number;
  total: number;
  simulations: number;
  best?: { params: Record<string, number>; time: number } | null;
}

export interface GridResult {
  x0: number;
  y0: number;
  step: number;
  nx: number;
  ny: number;
}

export interface RegionResult {
  grid: GridResult;
  rows?: string[];
  theta0?: number;
  theta_step?: number;
  ntheta?: number;
  layers?: string[][];
  area?: number;
  volume?: number;
  permissible: number;
  total: number;
  ra_covered: boolean | null;
  ra_failures: number[][];
  boundary?: Point[][];
  boundaries?: Point[][][];
  stats?: Record<string, unknown>;
  /** With `certify`: the time-step certificate (the rows then hold the converged outcomes). */
  certificate?: Certificate;
}

/** A checked point whose outcome the certificate changed, or that never agreed. */
export interface CertificateChange {
  x: number;
  y: number;
  theta?: number;
  /** Outcome letter at the nominal step. */
  before: string;
  /** Converged outcome letter. */
  after: string;
  /** The finer step of the first two successive steps that agreed (s). */
  dt: number;
  agreed: boolean;
}

/** Which cells on R_g's boundary and in R_a were re-simulated at finer steps, and what changed. */
export interface Certificate {
  dt: number;
  checked: number;
  boundary: number;
  ra: number;
  changed: number;
  unconverged: number;
  agreed_dt: number;
  max_halvings: number;
  rounds: number;
  settled: boolean;
  unchecked: number;
  max_rounds: number;
  simulations: number;
  changes: CertificateChange[];
}

/** The certificate of a search's optimum: its R_g's boundary and R_a certified. */
export interface SearchCertificate {
  params: Record<string, number>;
  ra_covered: boolean;
  ra_failures: number[][];
  permissible: number;
  total: number;
  simulations: number;
  region: Certificate;
}

/** What every job's document says of it, whatever its kind. */
export interface JobFields {
  id: string;
  name: string;
  status: JobStatus;
  /** Lattice points for a region, trials for a search, profile steps for a calibration. */
  progress: Progress;
  error: string | null;
  attempts: number;
  created_at: string;
  updated_at: string;
  started_at: string | null;
  finished_at: string | null;
}

export interface RegionJob extends JobFields {
  result: RegionResult | null;
  spec: Record<string, unknown>;
}

/** A region result as a job list shows it: counts only (`ra_failures` is how many points fail). */
export interface RegionSummary {
  grid: GridResult;
  theta0?: number;
  theta_step?: number;
  ntheta?: number;
  area?: number;
  volume?: number;
  permissible: number;
  total: number;
  ra_covered: boolean | null;
  ra_failures: number;
  stats?: Record<string, unknown>;
}

/** A region job as a list shows it. */
export interface RegionListItem extends JobFields {
  result: RegionSummary | null;
  spec: Record<string, unknown>;
}

export interface Trial {
  index: number;
  params: Record<string, number>;
  feasible: boolean;
  time: number;
  failed_points: number;
  failures: number[][];
  simulations: number;
  seconds: number;
  oracle: string;
}

export interface SearchResult {
  method: string;
  optimum: { params: Record<string, number>; time: number; robustness?: number | null } | null;
  trials: Trial[];
  ties: Record<string, number>[];
  trials_to_optimum: number | null;
  evaluations: number;
  /** Strategies the geometric pre-check found infeasible without a trial. */
  prechecked: number;
  /** Strategies settled infeasible without a trial by a failed strategy along the same hand path. */
  inferred: number;
  /** Whether no untried strategy can beat the optimum. */
  certified: boolean;
  /** Strategies in the space. */
  space_size: number;
  /** The lattice step on which R_a ⊆ R_g was checked (m). */
  grid_step: number;
  /** R_a's lattice points at `grid_step`, checked in every feasible trial. */
  ra_points: number;
  /** With `certify`: the optimum's time-step certificate. */
  certificate?: SearchCertificate;
}

export interface Proposal {
  trial_index: number;
  strategy: number;
  params: Record<string, number>;
  time: number;
  points: number[][];
}

export interface SearchJob extends JobFields {
  oracle: string;
  awaiting_bench: Proposal | null;
  result: SearchResult | null;
  spec: Record<string, unknown>;
}

export interface Geometry {
  object: Point[];
  finger_radius: number;
  finger_paths: Point[][];
  duration: number;
  ra: Point[] | null;
}

export interface Optimum {
  strategy: number;
  params: Record<string, number>;
  time: number;
  certified: boolean;
  region: RegionResult;
  geometry: Geometry;
}

export interface Pose {
  x: number;
  y: number;
  theta: number;
}

export type ContactMode = 'sticking' | 'sliding' | 'separating';

export interface Contact {
  /** Finger index (0-based). */
  finger: number;
  /** Contact point on the object (world frame, m). */
  point: Point;
  /** Unit normal from the finger into the object. */
  normal: Point;
  /** Normal force (N). */
  force: number;
  /** Tangential force along the normal turned +90° (N). */
  tangent_force: number;
  mode: ContactMode;
  /** The fingertip's mu_c: the cone is |tangent_force| <= friction * force. */
  friction: number;
}

export interface TrajectoryPoint {
  t: number;
  pose: Pose;
  fingers: Point[];
  contacts?: Contact[];
}

export interface SimulationResult {
  outcome: string;
  success: boolean;
  time: number;
  final_pose: Pose;
  steps: number;
  evaluations: number;
  /** The fingers' friction cones locked the object before the planned grasp. */
  wedged?: boolean;
  /** A jam with no consistent contact mode that no certificate proved a wedge. */
  unproved_wedge?: boolean;
  /** Frictional contact problems with several consistent solutions (the least-power one taken). */
  ambiguous_solves?: number;
  /** Steps across which a push line passed through a foot that stood still (feet only). */
  singular_crossings?: number;
  /** Object frame (m). */
  centre_of_friction?: Point;
  trajectory?: TrajectoryPoint[];
}

export interface AgreementCounts {
  compared: number;
  excluded: number;
  true_positive: number;
  false_positive: number;
  true_negative: number;
  false_negative: number;
  accuracy: number;
  iou: number;
  precision: number;
  recall: number;
}

export interface Agreement extends AgreementCounts {
  points: number;
  simulated_off_lattice: number;
  by_fingertip: Record<string, AgreementCounts>;
  disagreements: number[][];
}

export interface CheckedOutcome {
  x: number;
  y: number;
  theta: number;
  success: boolean;
  fingertip: string;
  notes: string;
  simulated: string;
  on_lattice: boolean;
  agrees: boolean | null;
  /** The fingertip label whose model simulated this pose; empty for the region's own model. */
  model?: string;
}

/** A fingertip model of a JSON bench upload: `fingertips: {label: {friction}}`. */
export interface FingertipModel {
  friction: number | number[];
}

export interface Verification {
  id: string;
  region_id: string;
  name: string;
  created_at: string;
  agreement: Agreement;
  outcomes?: CheckedOutcome[];
}

export interface Side {
  kind: 'region' | 'verification';
  id: string;
  name: string;
  points: number;
  permissible: number;
  region_id: string;
}

export interface Comparison {
  a: Side;
  b: Side;
  comparison: {
    a_points: number;
    b_points: number;
    shared: number;
    agreement: AgreementCounts;
    only_a: number[][];
    only_b: number[][];
  };
}

/** `fit.finger_friction`: the range of mu_c considered and the profile's grid points (docs/formats/calibration.md). */
export interface FitRange {
  min: number;
  max: number;
  steps?: number;
}

/** A trial of a CalibrationSpec's `bench` (m, rad). */
export interface BenchTrial {
  x: number;
  y: number;
  theta?: number;
  success: boolean;
}

/** A CalibrationSpec: a Scenario's setup without `initial_pose`, its bench trials and what to fit. */
export interface CalibrationSpec {
  object: ObjectSpec;
  support?: SupportSpec;
  fingers: FingersSpec;
  motion: MotionSpec;
  goal_pose?: Pose;
  tolerance?: number;
  dt?: number;
  bench?: BenchTrial[];
  fit: { finger_friction: FitRange };
  level?: number;
  folds?: number;
  seed?: number;
}

/** One evaluated mu_c of the profile likelihood. */
export interface ProfilePoint {
  finger_friction: number;
  log_likelihood: number;
  mismatches: number;
  compared: number;
  label_noise: number;
  in_confidence_set: boolean;
}

export interface CalibrationResult {
  parameters: { finger_friction: number };
  confidence: {
    /** [lo, hi]: the smallest and largest mu_c of the set. */
    finger_friction: Point;
    level: number;
    /** The set as disjoint intervals. */
    sets: { finger_friction: Point[] };
  };
  label_noise: number;
  identified: { finger_friction: boolean };
  agreement: { before: AgreementCounts; after: AgreementCounts };
  cross_validation: { folds: number; accuracy: number | null };
  profile: ProfilePoint[];
  trials: number;
  contradictory: number;
  simulations: number;
}

export interface CalibrationJob extends JobFields {
  /** The full result from GET /api/calibrations/{id}; the list reduces it to parameters and confidence. */
  result: CalibrationResult | Pick<CalibrationResult, 'parameters' | 'confidence'> | null;
  /** The stored job (null in the list). */
  spec: { groups: CalibrationSpec[]; verification_ids: string[] } | null;
}

/** `POST /api/calibrations/{id}/apply` answers the stored hand. */
export interface AppliedCalibration {
  hand_id: string;
  name: string;
  hand: HandSpec;
}

/** A candidate hand of a design: finger count, finger radius (m), fingertip friction. */
export interface DesignHand {
  kind: string;
  fingers: number;
  finger_radius: number;
  friction: number;
}

/** A part's optimal robust strategy for a hand (the search's optimum: params and T). */
export interface DesignOptimum {
  params: Record<string, number>;
  time: number;
  robustness?: number | null;
}

/** One part of a candidate hand in a DesignResult. */
export interface DesignPart {
  name: string;
  status: 'solved' | 'infeasible' | 'above_limit' | 'not_searched';
  optimum: DesignOptimum | null;
  ties: Record<string, number>[];
  rg_area: number | null;
  ra_area: number;
  lower_bound: number | null;
  weight: number;
  trials: number;
  evaluations: number;
}

/** A candidate hand of a DesignResult (in lists, without its parts). */
export interface DesignCandidate {
  hand: DesignHand;
  status: 'optimal' | 'feasible' | 'infeasible' | 'pruned' | 'open';
  total_time: number | null;
  bound?: number | null;
  lower_bound: number | null;
  infeasible_parts: string[];
  robustness: number | null;
  parts?: DesignPart[];
  evaluations: number;
}

/** The best hand of a DesignResult. */
export interface DesignBest {
  hand: DesignHand;
  total_time: number;
  robustness: number | null;
  parts: DesignPart[];
}

export interface DesignResult {
  method: string;
  best: DesignBest | null;
  candidates: DesignCandidate[];
  evaluations: number;
  time_simulations: number;
  searches: number;
  pairs: number;
  certified: boolean;
  warnings?: FieldError[];
}

/** A design job; its progress counts (hand, part) pairs settled, `best` the best complete hand so far. */
export interface DesignJob extends JobFields {
  result: DesignResult | null;
  /** The DesignSpec (null in the list). */
  spec: Record<string, unknown> | null;
}
