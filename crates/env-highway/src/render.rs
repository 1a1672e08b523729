//! Top-down pictures of the highway and of the scenarios' roads, like highway-env's
//! `rgb_array` rendering (`road/graphics.py`, `vehicle/graphics.py`): lanes and their
//! markings (straight, sine and circular lanes alike, marked along their own
//! coordinates), vehicles and objects as rotated rectangles, the ego in its own colour, the
//! view following the ego. Drawing only reads the simulation; nothing here affects the
//! physics.

use std::path::Path;

use crate::config::scenario::CommonKeys;
use crate::env::HighwayEnv;
use crate::error::{Error, Result};
use crate::lanes::Lane;
use crate::objects::{OBJECT_LENGTH, OBJECT_WIDTH, ObjectKind};
use crate::road::LineType;
use crate::vehicle::{LENGTH, WIDTH};
use crate::world::World;

/// Colour of the ground and the road (`LaneGraphics`' GREY).
pub const GREY: [u8; 3] = [100, 100, 100];
/// Colour of the lane markings.
pub const WHITE: [u8; 3] = [255, 255, 255];
/// Colour of the ego (`VehicleGraphics.EGO_COLOR`, GREEN).
pub const EGO_COLOR: [u8; 3] = [50, 200, 0];
/// Colour of the traffic (`VehicleGraphics.DEFAULT_COLOR`, YELLOW).
pub const TRAFFIC_COLOR: [u8; 3] = [200, 200, 0];
/// Colour of a crashed vehicle (`VehicleGraphics.RED`).
pub const CRASHED_COLOR: [u8; 3] = [255, 100, 100];
/// Colour of the vehicles' outline (`VehicleGraphics.BLACK`).
pub const OUTLINE_COLOR: [u8; 3] = [60, 60, 60];
/// Period of the dashed markings \[m\] (`LaneGraphics.STRIPE_SPACING`).
pub const STRIPE_SPACING: f64 = 4.33;
/// Length of one dash \[m\] (`LaneGraphics.STRIPE_LENGTH`).
pub const STRIPE_LENGTH: f64 = 3.0;
/// Width of a marking \[m\] (`LaneGraphics.STRIPE_WIDTH`).
pub const STRIPE_WIDTH: f64 = 0.3;
/// Colour of an obstacle (`RoadObjectGraphics`: YELLOW; RED once crashed into).
pub const OBSTACLE_COLOR: [u8; 3] = [200, 200, 0];
/// Colour of a landmark (`RoadObjectGraphics`: BLUE; GREEN once hit).
pub const LANDMARK_COLOR: [u8; 3] = [100, 200, 255];
/// Colour of a landmark that was hit.
pub const HIT_LANDMARK_COLOR: [u8; 3] = [50, 200, 0];
/// The most marks drawn along one lane side: far more than any view shows.
const MAX_MARKS_PER_LINE: usize = 4096;

/// An RGB image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width \[px\].
    pub width: u32,
    /// Height \[px\].
    pub height: u32,
    /// `width * height` RGB pixels, row after row.
    pub pixels: Vec<u8>,
}

impl Frame {
    fn new(width: u32, height: u32, colour: [u8; 3]) -> Self {
        let mut pixels = Vec::with_capacity((width * height * 3) as usize);
        for _ in 0..width * height {
            pixels.extend_from_slice(&colour);
        }
        Frame {
            width,
            height,
            pixels,
        }
    }

    /// The colour of a pixel.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.width + x) * 3) as usize;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Fill a convex polygon given in pixel coordinates (pixel centres inside are painted).
    fn fill_convex(&mut self, pts: &[[f64; 2]], colour: [u8; 3]) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in pts {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        let clamp = |v: f64, hi: u32| v.max(0.0).min(hi as f64) as u32;
        let (xs, xe) = (
            clamp(x0.floor(), self.width),
            clamp(x1.ceil() + 1.0, self.width),
        );
        let (ys, ye) = (
            clamp(y0.floor(), self.height),
            clamp(y1.ceil() + 1.0, self.height),
        );
        let n = pts.len();
        for y in ys..ye {
            for x in xs..xe {
                let c = [x as f64 + 0.5, y as f64 + 0.5];
                let mut sign = 0i8;
                let inside = (0..n).all(|k| {
                    let (a, b) = (pts[k], pts[(k + 1) % n]);
                    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
                    let s = if cross > 0.0 {
                        1
                    } else if cross < 0.0 {
                        -1
                    } else {
                        0
                    };
                    if s == 0 {
                        return true;
                    }
                    if sign == 0 {
                        sign = s;
                    }
                    s == sign
                });
                if inside {
                    let i = ((y * self.width + x) * 3) as usize;
                    self.pixels[i..i + 3].copy_from_slice(&colour);
                }
            }
        }
    }

    /// Encode as PNG.
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(io_error)?;
            writer.write_image_data(&self.pixels).map_err(io_error)?;
        }
        Ok(out)
    }

    /// Write a PNG file.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let bytes = self.to_png()?;
        write_file(path.as_ref(), &bytes)
    }
}

fn io_error(e: impl std::fmt::Display) -> Error {
    Error::Io(e.to_string())
}

/// Writes a picture atomically, so an interrupted run never leaves half an image.
fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    rl_io::write_atomic(path, bytes).map_err(|e| Error::Io(e.to_string()))
}

/// The camera: world metres to pixels, centred on the ego as the reference's `WorldSurface`.
struct Camera {
    origin: [f64; 2],
    scaling: f64,
}

impl Camera {
    fn pix(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.origin[0]) * self.scaling,
            (p[1] - self.origin[1]) * self.scaling,
        ]
    }
}

/// The corners of a `length x width` rectangle centred at `c` with heading `h`.
fn rectangle(c: [f64; 2], length: f64, width: f64, h: f64) -> [[f64; 2]; 4] {
    let (cs, sn) = (h.cos(), h.sin());
    [[-1.0, -1.0], [-1.0, 1.0], [1.0, 1.0], [1.0, -1.0]].map(|[a, b]| {
        let (dx, dy) = (a * length / 2.0, b * width / 2.0);
        [c[0] + cs * dx - sn * dy, c[1] + sn * dx + cs * dy]
    })
}

fn draw_vehicle(
    frame: &mut Frame,
    cam: &Camera,
    position: [f64; 2],
    heading: f64,
    colour: [u8; 3],
) {
    let outline = rectangle(position, LENGTH, WIDTH, heading).map(|p| cam.pix(p));
    frame.fill_convex(&outline, OUTLINE_COLOR);
    let border = 1.0 / cam.scaling;
    let body = rectangle(
        position,
        LENGTH - 2.0 * border,
        WIDTH - 2.0 * border,
        heading,
    )
    .map(|p| cam.pix(p));
    frame.fill_convex(&body, colour);
    // A darker windshield band towards the front shows the heading.
    let (cs, sn) = (heading.cos(), heading.sin());
    let front = [
        position[0] + cs * LENGTH * 0.25,
        position[1] + sn * LENGTH * 0.25,
    ];
    let shade = colour.map(|c| (c as f32 * 0.7) as u8);
    let glass = rectangle(front, LENGTH * 0.15, WIDTH * 0.7, heading).map(|p| cam.pix(p));
    frame.fill_convex(&glass, shade);
}

/// Render the current state of `env` with its config's `screen_width`, `screen_height`,
/// `scaling` and `centering_position`.
pub fn render(env: &HighwayEnv) -> Frame {
    let c = env.config();
    let (w, h) = (c.screen_width, c.screen_height);
    let mut frame = Frame::new(w, h, GREY);
    let ego = env.ego();
    let cam = Camera {
        origin: [
            ego.position[0] - c.centering_position[0] * w as f64 / c.scaling,
            ego.position[1] - c.centering_position[1] * h as f64 / c.scaling,
        ],
        scaling: c.scaling,
    };
    let view = [
        cam.origin[0] - 10.0,
        cam.origin[0] + w as f64 / c.scaling + 10.0,
    ];
    for lane in env.road().network.lanes() {
        for (side, line) in lane.line_types.iter().enumerate() {
            let lateral = if side == 0 {
                -lane.width / 2.0
            } else {
                lane.width / 2.0
            };
            let y = lane.start[1] + lateral;
            let (s0, s1) = (
                view[0].max(lane.start[0]),
                view[1].min(lane.start[0] + lane.length),
            );
            match line {
                LineType::None => {}
                LineType::Striped => {
                    let mut s = (s0 / STRIPE_SPACING).floor() * STRIPE_SPACING;
                    while s < s1 {
                        let mark = rectangle(
                            [s + STRIPE_LENGTH / 2.0, y],
                            STRIPE_LENGTH,
                            STRIPE_WIDTH,
                            0.0,
                        );
                        frame.fill_convex(&mark.map(|p| cam.pix(p)), WHITE);
                        s += STRIPE_SPACING;
                    }
                }
                LineType::Continuous | LineType::ContinuousLine => {
                    let mark = rectangle([(s0 + s1) / 2.0, y], s1 - s0, STRIPE_WIDTH, 0.0);
                    frame.fill_convex(&mark.map(|p| cam.pix(p)), WHITE);
                }
            }
        }
    }
    for (i, v) in env.road().vehicles.iter().enumerate() {
        if v.position[0] < view[0] || v.position[0] > view[1] {
            continue;
        }
        let is_ego = i == env.ego_index();
        if is_ego && !c.render_agent {
            continue;
        }
        let colour = if v.crashed {
            CRASHED_COLOR
        } else if is_ego {
            EGO_COLOR
        } else {
            TRAFFIC_COLOR
        };
        draw_vehicle(&mut frame, &cam, v.position, v.heading, colour);
    }
    frame
}

/// A band `width` wide from `a` to `b` (a marking between two points of a lane side).
fn band(a: [f64; 2], b: [f64; 2], width: f64) -> [[f64; 2]; 4] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let norm = (dx * dx + dy * dy).sqrt().max(1e-12);
    let (nx, ny) = (-dy / norm * width / 2.0, dx / norm * width / 2.0);
    [
        [a[0] + nx, a[1] + ny],
        [b[0] + nx, b[1] + ny],
        [b[0] - nx, b[1] - ny],
        [a[0] - nx, a[1] - ny],
    ]
}

/// The markings of one lane within `reach` metres of `centre` (`LaneGraphics.display`):
/// dashes of [`STRIPE_LENGTH`] every [`STRIPE_SPACING`] on a striped side, segments of
/// [`STRIPE_SPACING`] end to end on a continuous one, each between two points of the side.
fn draw_lane(frame: &mut Frame, cam: &Camera, lane: &Lane, centre: [f64; 2], reach: f64) {
    let length = lane.length();
    if !(length.is_finite() && length > 0.0) {
        return;
    }
    if let Some(b) = lane.bounds() {
        let margin = reach + lane.sides.width;
        let outside = centre[0] < b[0] - margin
            || centre[0] > b[2] + margin
            || centre[1] < b[1] - margin
            || centre[1] > b[3] + margin;
        if outside {
            return;
        }
    }
    // The visible stretch: around the view's centre along the lane, the whole of a short
    // lane (an arc's coordinate wraps).
    let (s0, s1) = if length <= 2.0 * reach {
        (0.0, length)
    } else {
        let s = lane.local_coordinates(centre).0;
        ((s - reach).max(0.0), (s + reach).min(length))
    };
    if s0 >= s1 {
        return;
    }
    let half = lane.sides.width / 2.0;
    for (side, line) in lane.sides.line_types.iter().enumerate() {
        let lateral = if side == 0 { -half } else { half };
        let (step, dash) = match line {
            LineType::None => continue,
            LineType::Striped => (STRIPE_SPACING, STRIPE_LENGTH),
            LineType::Continuous | LineType::ContinuousLine => (STRIPE_SPACING, STRIPE_SPACING),
        };
        let mut s = (s0 / step).floor() * step;
        let mut marks = 0;
        while s < s1 && marks < MAX_MARKS_PER_LINE {
            let (a, b) = (s.max(0.0), (s + dash).min(length));
            if a < b {
                let mark = band(
                    lane.position(a, lateral),
                    lane.position(b, lateral),
                    STRIPE_WIDTH,
                );
                frame.fill_convex(&mark.map(|p| cam.pix(p)), WHITE);
            }
            s += step;
            marks += 1;
        }
    }
}

/// Render a scenario's `world` around vehicle `ego` with the screen, scaling and centring
/// of `keys`: every lane's markings, the objects, then the vehicles.
pub fn render_world(world: &World, ego: usize, keys: &CommonKeys) -> Frame {
    let (w, h) = (keys.screen_width, keys.screen_height);
    let mut frame = Frame::new(w, h, GREY);
    let Some(me) = world.vehicles.get(ego) else {
        return frame;
    };
    let cam = Camera {
        origin: [
            me.position[0] - keys.centering_position[0] * w as f64 / keys.scaling,
            me.position[1] - keys.centering_position[1] * h as f64 / keys.scaling,
        ],
        scaling: keys.scaling,
    };
    let (vw, vh) = (w as f64 / keys.scaling, h as f64 / keys.scaling);
    let centre = [cam.origin[0] + vw / 2.0, cam.origin[1] + vh / 2.0];
    let reach = (vw * vw + vh * vh).sqrt() / 2.0 + LENGTH;
    let seen = |p: [f64; 2]| (p[0] - centre[0]).abs() <= reach && (p[1] - centre[1]).abs() <= reach;
    for (_, lane) in world.network.lanes_with_ids() {
        draw_lane(&mut frame, &cam, lane, centre, reach);
    }
    for o in world.objects.iter().filter(|o| seen(o.position)) {
        let colour = match o.kind {
            ObjectKind::Obstacle if o.crashed => CRASHED_COLOR,
            ObjectKind::Obstacle => OBSTACLE_COLOR,
            ObjectKind::Landmark if o.hit => HIT_LANDMARK_COLOR,
            ObjectKind::Landmark => LANDMARK_COLOR,
        };
        let body = rectangle(o.position, OBJECT_LENGTH, OBJECT_WIDTH, o.heading);
        frame.fill_convex(&body.map(|p| cam.pix(p)), colour);
    }
    for (i, v) in world.vehicles.iter().enumerate() {
        if !seen(v.position) || (i == ego && !keys.render_agent) {
            continue;
        }
        let colour = if v.crashed {
            CRASHED_COLOR
        } else if i == ego {
            EGO_COLOR
        } else {
            TRAFFIC_COLOR
        };
        draw_vehicle(&mut frame, &cam, v.position, v.heading, colour);
    }
    frame
}

/// Collects frames of an episode and writes them as an animated GIF.
#[derive(Debug, Clone, Default)]
pub struct GifRecorder {
    frames: Vec<Frame>,
}

impl GifRecorder {
    /// An empty recording.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add the current picture of `env`.
    pub fn capture(&mut self, env: &HighwayEnv) {
        self.frames.push(render(env));
    }

    /// Add a picture drawn elsewhere (a scenario's [`render_world`]).
    pub fn push(&mut self, frame: Frame) {
        self.frames.push(frame);
    }

    /// Number of frames recorded.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether no frame was recorded.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Encode the frames as a looping GIF at `fps` frames per second.
    pub fn to_gif(&self, fps: f64) -> Result<Vec<u8>> {
        let first = self
            .frames
            .first()
            .ok_or_else(|| Error::Io("no frame to encode".into()))?;
        if !(fps > 0.0 && fps.is_finite()) {
            return Err(Error::Io(format!("fps must be positive, got {fps}")));
        }
        let (w, h) = (
            u16::try_from(first.width).map_err(io_error)?,
            u16::try_from(first.height).map_err(io_error)?,
        );
        let mut out = Vec::new();
        {
            let mut encoder = gif::Encoder::new(&mut out, w, h, &[]).map_err(io_error)?;
            encoder
                .set_repeat(gif::Repeat::Infinite)
                .map_err(io_error)?;
            let delay = (100.0 / fps).round().max(1.0) as u16;
            for f in &self.frames {
                if f.width != first.width || f.height != first.height {
                    return Err(Error::Io("frames of different sizes".into()));
                }
                let mut frame = gif::Frame::from_rgb_speed(w, h, &f.pixels, 10);
                frame.delay = delay;
                encoder.write_frame(&frame).map_err(io_error)?;
            }
        }
        Ok(out)
    }

    /// Write the frames as a GIF file.
    pub fn save_gif(&self, path: impl AsRef<Path>, fps: f64) -> Result<()> {
        let bytes = self.to_gif(fps)?;
        write_file(path.as_ref(), &bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::HighwayConfig;
    use rl_core::Env;

    #[test]
    fn the_ego_is_drawn_in_its_colour_where_the_camera_puts_it() {
        let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
        env.reset(Some(1));
        let frame = render(&env);
        assert_eq!((frame.width, frame.height), (600, 150));
        // The ego's centre sits at (0.3 w, 0.5 h).
        assert_eq!(frame.pixel(180, 75), EGO_COLOR);
        assert!(frame.pixels.chunks(3).any(|p| p == TRAFFIC_COLOR));
        assert!(frame.pixels.chunks(3).any(|p| p == WHITE));
        let png = frame.to_png().unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let mut gif = GifRecorder::new();
        gif.capture(&env);
        env.step(1).unwrap();
        gif.capture(&env);
        let bytes = gif.to_gif(2.0).unwrap();
        assert_eq!(&bytes[..6], b"GIF89a");
        assert!(GifRecorder::new().to_gif(2.0).is_err());
    }

    #[test]
    fn a_scenario_s_curved_lanes_are_marked_along_their_sides_and_its_ego_centred() {
        use crate::lanes::Shape;
        use crate::scenarios::any::AnyScenarioEnv;
        let env = AnyScenarioEnv::new("roundabout-v0", &serde_json::json!({}), 0).unwrap();
        let frame = env.render();
        assert_eq!((frame.width, frame.height), (600, 600));
        // roundabout-v0 centres the ego at (0.5 w, 0.6 h).
        let ego = &env.world().vehicles[env.ego_index()];
        assert_eq!(frame.pixel(300, 360), EGO_COLOR, "{:?}", ego.position);
        // The middle of a dash of a ring lane's striped side is white where the camera
        // puts it.
        let scaling = env.config_json()["scaling"].as_f64().unwrap();
        let origin = [
            ego.position[0] - 0.5 * 600.0 / scaling,
            ego.position[1] - 0.6 * 600.0 / scaling,
        ];
        let mut checked = 0;
        for (_, lane) in env.world().network.lanes_with_ids() {
            let Shape::Circular(_) = lane.shape else {
                continue;
            };
            for (side, line) in lane.sides.line_types.iter().enumerate() {
                if *line != LineType::Striped {
                    continue;
                }
                let lateral = if side == 0 { -2.0 } else { 2.0 };
                let p = lane.position(STRIPE_SPACING + STRIPE_LENGTH / 2.0, lateral);
                let px = ((p[0] - origin[0]) * scaling, (p[1] - origin[1]) * scaling);
                if (0.0..600.0).contains(&px.0) && (0.0..600.0).contains(&px.1) {
                    assert_eq!(frame.pixel(px.0 as u32, px.1 as u32), WHITE, "{p:?}");
                    checked += 1;
                }
            }
        }
        assert!(checked >= 4, "{checked} ring marks in view");
        // merge's obstacle, at the end of the ramp, is drawn where it is when in view.
        let config = serde_json::json!({"screen_width": 1200, "scaling": 2, "centering_position": [0.1, 0.5]});
        let merge = AnyScenarioEnv::new("merge-v0", &config, 0).unwrap();
        let (ego, obstacle) = (
            &merge.world().vehicles[merge.ego_index()],
            &merge.world().objects[0],
        );
        let px = [
            120.0 + (obstacle.position[0] - ego.position[0]) * 2.0,
            75.0 + (obstacle.position[1] - ego.position[1]) * 2.0,
        ];
        assert!(px[0] < 1200.0 && px[1] < 150.0, "{px:?}");
        assert_eq!(
            merge.render().pixel(px[0] as u32, px[1] as u32),
            OBSTACLE_COLOR
        );
    }
}
