// The paper's example documents of examples/, embedded at build time (vite imports them as text; build.rs
// reruns the dashboard build when they change). Each says what kind of document it is
// (docs/formats/): a RegionSpec can be launched as a region job, a SearchSpec as a search, a DesignSpec
// as a design; a Scenario is
// one grasp (POST /api/simulations), not a region: its hand's region is named instead.

import designFamily from '../../examples/design-family.json?raw';
import fig4 from '../../examples/fig4-disc.json?raw';
import fig4Normal from '../../examples/fig4-disc-normal-tips.json?raw';
import fig7 from '../../examples/fig7-rectangle.json?raw';
import fig11 from '../../examples/fig11-rectangle.json?raw';
import fig16 from '../../examples/fig16-search.json?raw';
import table1a from '../../examples/table1-a.json?raw';
import table1aNormal from '../../examples/table1-a-normal-tips.json?raw';
import table1b from '../../examples/table1-b.json?raw';
import table1c from '../../examples/table1-c.json?raw';
import table1d from '../../examples/table1-d.json?raw';

export type DocKind = 'RegionSpec' | 'SearchSpec' | 'DesignSpec' | 'Scenario';

export interface Example {
  /** The file under examples/. */
  file: string;
  /** The figure or table of the paper. */
  title: string;
  kind: DocKind;
  /** What it is, in a line. */
  about: string;
  /** For a Scenario: the example that maps the same hand's region. */
  regionOf?: string;
  text: string;
}

export const EXAMPLES: Example[] = [
  {
    file: 'table1-a.json',
    title: 'Table I (a)',
    kind: 'RegionSpec',
    about: 'disc r = 10 mm, 3-finger chuck closing without turning (l0 = 30 mm, l̇ = −1.875 mm/s, θ̇ = 0), R_a a 10 mm disc',
    text: table1a,
  },
  {
    file: 'table1-b.json',
    title: 'Table I (b)',
    kind: 'RegionSpec',
    about: 'as (a) but starting closer (l0 = 20 mm)',
    text: table1b,
  },
  {
    file: 'table1-c.json',
    title: 'Table I (c)',
    kind: 'RegionSpec',
    about: 'as (a) but closing three times faster while turning (l̇ = −5.625 mm/s, θ̇ = 45 deg/s)',
    text: table1c,
  },
  {
    file: 'table1-d.json',
    title: 'Table I (d)',
    kind: 'RegionSpec',
    about: 'as (a) while turning (θ̇ = 45 deg/s): the region of Fig. 4’s hand (Fig. 9)',
    text: table1d,
  },
  {
    file: 'table1-a-normal-tips.json',
    title: 'Table I (a), normal tips',
    kind: 'RegionSpec',
    about: 'Table I (a) with frictional fingertips (μ_c = 0.3, label “normal”, as Fig. 14 (b))',
    text: table1aNormal,
  },
  {
    file: 'fig11-rectangle.json',
    title: 'Fig. 11',
    kind: 'RegionSpec',
    about: 'the rectangle of Fig. 7 with four linear fingers, R_g over (x, y, θ) for θ within ±25 deg',
    text: fig11,
  },
  {
    file: 'fig16-search.json',
    title: 'Fig. 16',
    kind: 'SearchSpec',
    about: 'the fastest chuck strategy (l̇, θ̇, l0 over 847 strategies) whose R_g holds a 10 mm disc R_a',
    text: fig16,
  },
  {
    file: 'design-family.json',
    title: 'A family of three parts',
    kind: 'DesignSpec',
    about: 'a 12 mm washer, a 6 mm pin and a hexagonal nut for 18 candidate hands (3-5 fingers, 4-6 mm, μ_c 0 or 0.3): the paper’s universal hand',
    text: designFamily,
  },
  {
    file: 'fig4-disc.json',
    title: 'Fig. 4',
    kind: 'Scenario',
    about: 'one grasp of the disc from (9, 10) mm',
    regionOf: 'table1-d.json',
    text: fig4,
  },
  {
    file: 'fig4-disc-normal-tips.json',
    title: 'Fig. 4, normal tips',
    kind: 'Scenario',
    about: 'Fig. 4’s grasp with frictional fingertips (μ_c = 0.3): it wedges',
    text: fig4Normal,
  },
  {
    file: 'fig7-rectangle.json',
    title: 'Fig. 7',
    kind: 'Scenario',
    about: 'one grasp of the rectangle by four linear fingers from (8, −2) mm, θ = −10 deg',
    regionOf: 'fig11-rectangle.json',
    text: fig7,
  },
];

export const exampleByFile = (file: string) => EXAMPLES.find((e) => e.file === file);

/** The example as a request body: its document with a `name` first (the API's job name). */
export function exampleBody(e: Example): string {
  const doc = JSON.parse(e.text) as Record<string, unknown>;
  return JSON.stringify({ name: `${e.title} (examples/${e.file})`, ...doc }, null, 2);
}
