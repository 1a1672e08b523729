//! Top-down pictures of the highway and of the scenarios' roads, drawn as highway-env's
//! `EnvViewer` draws them (`road/graphics.py`, `vehicle/graphics.py`) with pygame's
//! operations as [`crate::canvas`] performs them: a grey ground, each lane's stripes at
//! the reference's spacing, objects and vehicles as outlined sprites turned by their
//! heading, the window following the ego. The `rgb_array` frames and the
//! `GrayscaleObservation` come from here. Drawing only reads the simulation.

#[cfg(feature = "render")]
use std::path::Path;

use crate::canvas::{Canvas, Rgba};
use crate::config::scenario::CommonKeys;
#[cfg(feature = "render")]
use crate::error::{Error, Result};
use crate::lanes::Lane;
use crate::objects::{OBJECT_LENGTH, OBJECT_WIDTH, ObjectKind};
use crate::road::{LineType, StraightLane, py_floor_div};
use crate::traffic::Road;
use crate::vehicle::{LENGTH, VehicleKind, WIDTH};
use crate::world::World;

/// Colour of the ground and the road (`LaneGraphics`' GREY).
pub const GREY: [u8; 3] = [100, 100, 100];
/// Colour of the lane markings.
pub const WHITE: [u8; 3] = [255, 255, 255];
/// Colour of the ego (`VehicleGraphics.EGO_COLOR`, GREEN).
pub const EGO_COLOR: [u8; 3] = [50, 200, 0];
/// Colour of IDM traffic (`VehicleGraphics.get_color`: an `IDMVehicle` is BLUE).
pub const TRAFFIC_COLOR: [u8; 3] = [100, 200, 255];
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
/// The most stripes drawn along one lane side: far more than any view within
/// `config::limits` asks for.
const MAX_MARKS_PER_LINE: i32 = 1 << 16;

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
    /// Draws a line `width` pixels thick from pixel `a` to pixel `b` (`pygame.draw.line`),
    /// whatever of it falls inside the frame.
    pub fn line(&mut self, a: [i32; 2], b: [i32; 2], colour: [u8; 3], width: i32) {
        let mut canvas = Canvas {
            width: self.width as i32,
            height: self.height as i32,
            pixels: std::mem::take(&mut self.pixels)
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]])
                .collect(),
        };
        canvas.line(a, b, colour, width);
        self.pixels = canvas.pixels.into_flattened();
    }

    /// The colour of a pixel.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.width + x) * 3) as usize;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Encode as PNG.
    #[cfg(feature = "render")]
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
    #[cfg(feature = "render")]
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let bytes = self.to_png()?;
        write_file(path.as_ref(), &bytes)
    }
}

#[cfg(feature = "render")]
fn io_error(e: impl std::fmt::Display) -> Error {
    Error::Io(e.to_string())
}

#[cfg(feature = "render")]
/// Writes a picture atomically, so an interrupted run never leaves half an image.
fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    rl_io::write_atomic(path, bytes).map_err(|e| Error::Io(e.to_string()))
}

/// The window a picture shows: its size, its scale and where the observed vehicle sits
/// in it (the reference's `WorldSurface` under an `EnvViewer` of these config keys).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Width \[px\] (`screen_width`).
    pub width: u32,
    /// Height \[px\] (`screen_height`).
    pub height: u32,
    /// Pixels per metre (`scaling`).
    pub scaling: f64,
    /// Where the observed vehicle sits, as fractions of the width and height
    /// (`centering_position`).
    pub centering_position: [f64; 2],
}

impl View {
    /// The pixel of a point `offset` metres from the observed vehicle (where `vec2pix`
    /// puts it): the centring position plus the offset at the view's scaling.
    pub fn pixel_of_offset(&self, offset: [f64; 2]) -> [i32; 2] {
        [
            int(offset[0] * self.scaling + self.centering_position[0] * f64::from(self.width)),
            int(offset[1] * self.scaling + self.centering_position[1] * f64::from(self.height)),
        ]
    }

    /// The view of a scenario's config keys.
    pub fn of_keys(keys: &CommonKeys) -> Self {
        View {
            width: keys.screen_width,
            height: keys.screen_height,
            scaling: keys.scaling,
            centering_position: keys.centering_position,
        }
    }
}

/// What a body looks like: a vehicle (with headlights) or a road object, and its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Look {
    /// A vehicle `LENGTH x WIDTH`, in this colour.
    Vehicle([u8; 3]),
    /// A road object `OBJECT_LENGTH x OBJECT_WIDTH`, in this colour.
    Object([u8; 3]),
}

/// One vehicle or object to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Centre \[m\].
    pub position: [f64; 2],
    /// Heading \[rad\].
    pub heading: f64,
    /// Its kind and colour.
    pub look: Look,
}

/// A vehicle's colour (`VehicleGraphics.get_color`): red once crashed, else green for the
/// controlled `MDPVehicle` and blue for IDM traffic.
pub fn vehicle_colour(kind: VehicleKind, crashed: bool) -> [u8; 3] {
    match kind {
        _ if crashed => CRASHED_COLOR,
        VehicleKind::Mdp => EGO_COLOR,
        VehicleKind::Idm => TRAFFIC_COLOR,
    }
}

/// A road object's colour (`RoadObjectGraphics.get_color`).
pub fn object_colour(kind: ObjectKind, crashed: bool, hit: bool) -> [u8; 3] {
    match kind {
        ObjectKind::Obstacle if crashed => CRASHED_COLOR,
        ObjectKind::Obstacle => OBSTACLE_COLOR,
        ObjectKind::Landmark if hit => HIT_LANDMARK_COLOR,
        ObjectKind::Landmark => LANDMARK_COLOR,
    }
}

/// What drawing needs of a lane: its length, coordinates and side lines.
pub trait MarkedLane {
    /// Length of the centre line \[m\].
    fn marked_length(&self) -> f64;
    /// Longitudinal coordinate of a world point \[m\].
    fn longitudinal(&self, position: [f64; 2]) -> f64;
    /// The world point at these lane coordinates \[m\].
    fn point(&self, longitudinal: f64, lateral: f64) -> [f64; 2];
    /// Width at a longitudinal coordinate \[m\].
    fn marked_width(&self, longitudinal: f64) -> f64;
    /// Lines on the (left, right) side.
    fn lines(&self) -> [LineType; 2];
    /// A box holding the centre line's band (see [`Lane::bounds`]), if known.
    fn marked_bounds(&self) -> Option<[f64; 4]> {
        None
    }
}

impl MarkedLane for StraightLane {
    fn marked_length(&self) -> f64 {
        self.length
    }
    fn longitudinal(&self, position: [f64; 2]) -> f64 {
        self.local_coordinates(position).0
    }
    fn point(&self, longitudinal: f64, lateral: f64) -> [f64; 2] {
        self.position(longitudinal, lateral)
    }
    fn marked_width(&self, _longitudinal: f64) -> f64 {
        self.width
    }
    fn lines(&self) -> [LineType; 2] {
        self.line_types
    }
}

impl MarkedLane for Lane {
    fn marked_length(&self) -> f64 {
        self.length()
    }
    fn longitudinal(&self, position: [f64; 2]) -> f64 {
        self.local_coordinates(position).0
    }
    fn point(&self, longitudinal: f64, lateral: f64) -> [f64; 2] {
        self.position(longitudinal, lateral)
    }
    fn marked_width(&self, longitudinal: f64) -> f64 {
        self.width_at(longitudinal)
    }
    fn lines(&self) -> [LineType; 2] {
        self.sides.line_types
    }
    fn marked_bounds(&self) -> Option<[f64; 4]> {
        self.bounds()
    }
}

/// Python's `int()` of a float, as pygame receives it: toward zero, saturating.
fn int(v: f64) -> i32 {
    v as i32
}

/// The drawing surface and its camera (`WorldSurface`), its pixels of type `P`: each
/// colour drawn becomes `paint(colour)` (RGB itself, or a gray level: every operation
/// paints whole colours, so painting gray levels gives the gray picture of the RGB one).
struct Surface<P, F> {
    canvas: Canvas<P>,
    origin: [f64; 2],
    scaling: f64,
    paint: F,
}

impl<P: Copy, F: Fn([u8; 3]) -> P> Surface<P, F> {
    /// A grey surface whose window puts `observer` at the view's centring position
    /// (`move_display_window_to`).
    fn new(view: &View, observer: [f64; 2], paint: F) -> Self {
        let (w, h) = (view.width as f64, view.height as f64);
        Surface {
            canvas: Canvas::new(int(w), int(h), paint(GREY)),
            origin: [
                observer[0] - view.centering_position[0] * w / view.scaling,
                observer[1] - view.centering_position[1] * h / view.scaling,
            ],
            scaling: view.scaling,
            paint,
        }
    }

    /// Whether no mark of a lane whose centre band lies in `bounds` can reach the canvas:
    /// its side lines are within half its width of the band, a line is a few pixels
    /// thick, and a generous margin covers the rounding of positions to pixels.
    fn misses(&self, bounds: [f64; 4], width: f64) -> bool {
        let line = f64::from(self.pix(STRIPE_WIDTH).max(1));
        let margin = width / 2.0 + (line + 2.0) / self.scaling + 1.0;
        let (w, h) = (
            f64::from(self.canvas.width) / self.scaling,
            f64::from(self.canvas.height) / self.scaling,
        );
        let (x0, y0) = (self.origin[0], self.origin[1]);
        bounds[2] + margin < x0
            || bounds[0] - margin > x0 + w
            || bounds[3] + margin < y0
            || bounds[1] - margin > y0 + h
    }

    /// A length in whole pixels (`pix`).
    fn pix(&self, length: f64) -> i32 {
        int(length * self.scaling)
    }

    /// A world point in pixels (`vec2pix`).
    fn vec2pix(&self, p: [f64; 2]) -> [i32; 2] {
        [
            self.pix(p[0] - self.origin[0]),
            self.pix(p[1] - self.origin[1]),
        ]
    }

    /// Whether a world point is within 50 pixels of the frame (`is_visible`).
    fn is_visible(&self, p: [f64; 2]) -> bool {
        let [x, y] = self.vec2pix(p);
        let margin = 50;
        -margin < x
            && x < self.canvas.width + margin
            && -margin < y
            && y < self.canvas.height + margin
    }

    /// A lane's side lines around the window (`LaneGraphics.display`): as many stripes
    /// as would cover twice the window's perimeter, from a multiple of the stripe spacing
    /// before the window's origin, each clipped to the lane.
    fn lane<L: MarkedLane + ?Sized>(&mut self, lane: &L) {
        if let Some(b) = lane.marked_bounds()
            && self.misses(b, lane.marked_width(0.0))
        {
            return;
        }
        let (w, h) = (self.canvas.width, self.canvas.height);
        let count = int((2 * (h + w)) as f64 / (STRIPE_SPACING * self.scaling));
        if count <= 0 {
            return;
        }
        let s_origin = lane.longitudinal(self.origin);
        let s0 = (py_floor_div(int(s_origin) as f64, STRIPE_SPACING) - (count / 2) as f64)
            * STRIPE_SPACING;
        let count = count.min(MAX_MARKS_PER_LINE);
        for (side, line) in lane.lines().into_iter().enumerate() {
            let lateral = |s: f64| (side as f64 - 0.5) * lane.marked_width(s);
            match line {
                LineType::None => {}
                LineType::Striped | LineType::Continuous => {
                    let dash = if line == LineType::Striped {
                        STRIPE_LENGTH
                    } else {
                        STRIPE_SPACING
                    };
                    for k in 0..count {
                        let start = s0 + k as f64 * STRIPE_SPACING;
                        self.stripe(lane, start, start + dash, lateral(start));
                    }
                }
                LineType::ContinuousLine => {
                    let end = s0 + count as f64 * STRIPE_SPACING + STRIPE_LENGTH;
                    self.stripe(lane, s0, end, lateral(s0));
                }
            }
        }
    }

    /// One stripe between two longitudinal coordinates clipped to the lane, drawn when
    /// longer than half a stripe (`draw_stripes`).
    fn stripe<L: MarkedLane + ?Sized>(&mut self, lane: &L, start: f64, end: f64, lateral: f64) {
        let length = lane.marked_length();
        let (a, b) = (start.max(0.0).min(length), end.max(0.0).min(length));
        if (a - b).abs() > 0.5 * STRIPE_LENGTH {
            let width = self.pix(STRIPE_WIDTH).max(1);
            let (pa, pb) = (
                self.vec2pix(lane.point(a, lateral)),
                self.vec2pix(lane.point(b, lateral)),
            );
            self.canvas.line(pa, pb, (self.paint)(WHITE), width);
        }
    }

    /// A vehicle (`VehicleGraphics.display`, without the tyres the reference draws only
    /// for plain `Vehicle`s): a body with two headlights and a dark outline on a square
    /// sprite `LENGTH + 2` metres wide, turned by the heading.
    fn vehicle(&mut self, body: &Body, colour: [u8; 3]) {
        if !self.is_visible(body.position) {
            return;
        }
        let (tire_length, headlight_length, headlight_width) = (1.0, 0.72, 0.6);
        let length = LENGTH + 2.0 * tire_length;
        let side = self.pix(length);
        let mut sprite = Canvas::new(side, side, [0u8; 4]);
        let rect = [
            self.pix(tire_length),
            self.pix(length / 2.0 - WIDTH / 2.0),
            self.pix(LENGTH),
            self.pix(WIDTH),
        ];
        let front = self.pix(tire_length + LENGTH - headlight_length);
        let light = [self.pix(headlight_length), self.pix(headlight_width)];
        let left = [
            front,
            self.pix(length / 2.0 - (1.4 * WIDTH) / 3.0),
            light[0],
            light[1],
        ];
        let right = [
            front,
            self.pix(length / 2.0 + (0.6 * WIDTH) / 5.0),
            light[0],
            light[1],
        ];
        sprite.rect(rect, opaque(colour), 0);
        sprite.rect(left, opaque(lighten(colour)), 0);
        sprite.rect(right, opaque(lighten(colour)), 0);
        sprite.rect(rect, opaque(OUTLINE_COLOR), 1);
        self.blit_turned(&sprite, body);
    }

    /// A road object (`RoadObjectGraphics.display`): a square with a dark outline.
    fn object(&mut self, body: &Body, colour: [u8; 3]) {
        let side = self.pix(OBJECT_LENGTH);
        let mut sprite = Canvas::new(side, side, [0u8; 4]);
        let rect = [
            0,
            self.pix(OBJECT_LENGTH / 2.0 - OBJECT_WIDTH / 2.0),
            self.pix(OBJECT_LENGTH),
            self.pix(OBJECT_WIDTH),
        ];
        sprite.rect(rect, opaque(colour), 0);
        sprite.rect(rect, opaque(OUTLINE_COLOR), 1);
        self.blit_turned(&sprite, body);
    }

    /// Turn a sprite by the body's heading (none below 2 degrees) about its centre and
    /// draw it centred on the body (`blit_rotate`).
    fn blit_turned(&mut self, sprite: &Canvas<Rgba>, body: &Body) {
        let h = if body.heading.abs() > 2.0 * std::f64::consts::PI / 180.0 {
            body.heading
        } else {
            0.0
        };
        let angle = (-h).to_degrees();
        let [px, py] = self.vec2pix(body.position);
        let (w, hh) = (sprite.width as f64, sprite.height as f64);
        let corners = [[0.0, 0.0], [w, 0.0], [w, -hh], [0.0, -hh]].map(|p| turn(p, angle));
        let min_x = corners.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        let max_y = corners
            .iter()
            .map(|p| p[1])
            .fold(f64::NEG_INFINITY, f64::max);
        let (ox, oy) = (w / 2.0, hh / 2.0);
        let pivot = [ox, -oy];
        let turned = turn(pivot, angle);
        let moved = [turned[0] - pivot[0], turned[1] - pivot[1]];
        let origin = [
            px as f64 - ox + min_x - moved[0],
            py as f64 - oy - max_y + moved[1],
        ];
        let image = sprite.rotated(angle as f32);
        self.canvas
            .blit_with(&image, int(origin[0]), int(origin[1]), &self.paint);
    }
}

/// `pygame.math.Vector2.rotate`: a vector turned by `degrees`, quarter turns exact.
fn turn(p: [f64; 2], degrees: f64) -> [f64; 2] {
    use std::f64::consts::{FRAC_PI_2, PI};
    const EPSILON: f64 = 1e-6;
    let mut angle = (degrees * (PI / 180.0)) % (2.0 * PI);
    if angle < 0.0 {
        angle += 2.0 * PI;
    }
    if (angle + EPSILON) % FRAC_PI_2 < 2.0 * EPSILON {
        match ((angle + EPSILON) / FRAC_PI_2) as i32 {
            1 => [-p[1], p[0]],
            2 => [-p[0], -p[1]],
            3 => [p[1], -p[0]],
            _ => p,
        }
    } else {
        let (s, c) = (angle.sin(), angle.cos());
        [c * p[0] - s * p[1], s * p[0] + c * p[1]]
    }
}

/// A colour as an opaque sprite pixel.
fn opaque([r, g, b]: [u8; 3]) -> Rgba {
    [r, g, b, 255]
}

/// A lighter shade (`VehicleGraphics.lighten`, ratio 0.68).
fn lighten(c: [u8; 3]) -> [u8; 3] {
    c.map(|v| ((v as f64 / 0.68) as u32).min(255) as u8)
}

/// Draw a scene as highway-env's `EnvViewer.display` does: a grey ground, every lane's
/// side lines, the objects, then the vehicles in road order, the window placing
/// `observer` at the view's centring position; each colour becomes `paint(colour)`.
fn draw_with<'a, L: MarkedLane + 'a, P: Copy>(
    view: &View,
    observer: [f64; 2],
    lanes: impl IntoIterator<Item = &'a L>,
    bodies: &[Body],
    paint: impl Fn([u8; 3]) -> P,
) -> Canvas<P> {
    let mut surface = Surface::new(view, observer, paint);
    for lane in lanes {
        surface.lane(lane);
    }
    for b in bodies {
        if let Look::Object(c) = b.look {
            surface.object(b, c);
        }
    }
    for b in bodies {
        if let Look::Vehicle(c) = b.look {
            surface.vehicle(b, c);
        }
    }
    surface.canvas
}

/// Draw a scene (see [`draw_with`]) as an RGB frame.
pub fn draw<'a, L: MarkedLane + 'a>(
    view: &View,
    observer: [f64; 2],
    lanes: impl IntoIterator<Item = &'a L>,
    bodies: &[Body],
) -> Frame {
    let c = draw_with(view, observer, lanes, bodies, |c| c);
    Frame {
        width: c.width as u32,
        height: c.height as u32,
        pixels: c.pixels.into_flattened(),
    }
}

/// The gray level of a colour: `np.dot(rgb, weights)` clipped to 0..255 and truncated.
pub fn gray_level(c: [u8; 3], weights: [f64; 3]) -> u8 {
    let v = c[0] as f64 * weights[0] + c[1] as f64 * weights[1] + c[2] as f64 * weights[2];
    v.clamp(0.0, 255.0) as u8
}

/// Draw a scene (see [`draw_with`]) straight in gray levels, row after row: the same
/// levels as [`grayscale`] of the RGB frame, without the frame.
pub fn draw_gray<'a, L: MarkedLane + 'a>(
    view: &View,
    observer: [f64; 2],
    lanes: impl IntoIterator<Item = &'a L>,
    bodies: &[Body],
    weights: [f64; 3],
) -> Canvas<u8> {
    draw_with(view, observer, lanes, bodies, |c| gray_level(c, weights))
}

/// A gray picture, row after row, laid out column after column (the reference's `W x H`)
/// into `out`.
pub fn transpose_into(picture: &Canvas<u8>, out: &mut [u8]) {
    let (w, h) = (picture.width as usize, picture.height as usize);
    assert_eq!(out.len(), w * h, "a gray picture has width x height levels");
    // In tiles of 16 x 16, so that reads and writes both run along a few lines.
    const TILE: usize = 16;
    for y0 in (0..h).step_by(TILE) {
        let y1 = (y0 + TILE).min(h);
        for x0 in (0..w).step_by(TILE) {
            let x1 = (x0 + TILE).min(w);
            for x in x0..x1 {
                let column = &mut out[x * h + y0..x * h + y1];
                for (k, slot) in column.iter_mut().enumerate() {
                    *slot = picture.pixels[(y0 + k) * w + x];
                }
            }
        }
    }
}

/// An env that can picture its current state as its `rgb_array` frame.
pub trait Pictured {
    /// The current picture, with the config's screen, scaling and centring.
    fn picture(&self) -> Frame;
}

/// Render the current state of `env` (its `rgb_array` frame).
pub fn render(env: &impl Pictured) -> Frame {
    env.picture()
}

/// The highway's vehicles, in road order.
pub fn road_bodies(road: &Road) -> Vec<Body> {
    road.vehicles
        .iter()
        .map(|v| Body {
            position: v.position,
            heading: v.heading,
            look: Look::Vehicle(vehicle_colour(v.kind, v.crashed)),
        })
        .collect()
}

/// The highway `road` seen through `view`, centred on vehicle `ego`.
pub fn render_road(road: &Road, ego: usize, view: &View) -> Frame {
    let observer = road.vehicles.get(ego).map_or([0.0, 0.0], |v| v.position);
    draw(view, observer, road.network.lanes(), &road_bodies(road))
}

/// The highway `road` seen through `view` in gray levels (see [`draw_gray`]).
pub fn render_road_gray(road: &Road, ego: usize, view: &View, weights: [f64; 3]) -> Canvas<u8> {
    let observer = road.vehicles.get(ego).map_or([0.0, 0.0], |v| v.position);
    draw_gray(
        view,
        observer,
        road.network.lanes(),
        &road_bodies(road),
        weights,
    )
}

/// The bodies of a scenario's world: its objects, then its vehicles in road order.
pub fn world_bodies(world: &World) -> Vec<Body> {
    let objects = world.objects.iter().map(|o| Body {
        position: o.position,
        heading: o.heading,
        look: Look::Object(object_colour(o.kind, o.crashed, o.hit)),
    });
    let vehicles = world.vehicles.iter().map(|v| Body {
        position: v.position,
        heading: v.heading,
        look: Look::Vehicle(vehicle_colour(v.kind, v.crashed)),
    });
    objects.chain(vehicles).collect()
}

/// Render a scenario's `world` around vehicle `ego` with the screen, scaling and centring
/// of `keys`: every lane's markings, the objects, then the vehicles.
pub fn render_world(world: &World, ego: usize, keys: &CommonKeys) -> Frame {
    render_world_view(world, ego, &View::of_keys(keys))
}

/// A scenario's `world` seen through `view`, centred on vehicle `ego` (the origin if there
/// is none).
pub fn render_world_view(world: &World, ego: usize, view: &View) -> Frame {
    let observer = world.vehicles.get(ego).map_or([0.0, 0.0], |v| v.position);
    let lanes = world.network.lanes_with_ids().map(|(_, lane)| lane);
    draw(view, observer, lanes, &world_bodies(world))
}

/// A scenario's `world` seen through `view` in gray levels (see [`draw_gray`]).
pub fn render_world_gray(world: &World, ego: usize, view: &View, weights: [f64; 3]) -> Canvas<u8> {
    let observer = world.vehicles.get(ego).map_or([0.0, 0.0], |v| v.position);
    let lanes = world.network.lanes_with_ids().map(|(_, lane)| lane);
    draw_gray(view, observer, lanes, &world_bodies(world), weights)
}

/// A frame in gray levels, `np.dot(rgb, weights)` clipped to 0..255 and truncated, laid
/// out column after column (the reference's `W x H` observation).
pub fn grayscale(frame: &Frame, weights: [f64; 3]) -> Vec<u8> {
    let picture = Canvas {
        width: frame.width as i32,
        height: frame.height as i32,
        pixels: frame
            .pixels
            .chunks_exact(3)
            .map(|p| gray_level([p[0], p[1], p[2]], weights))
            .collect(),
    };
    let mut out = vec![0u8; frame.width as usize * frame.height as usize];
    transpose_into(&picture, &mut out);
    out
}

#[cfg(feature = "render")]
/// Collects frames of an episode and writes them as an animated GIF.
#[derive(Debug, Clone, Default)]
pub struct GifRecorder {
    frames: Vec<Frame>,
}

#[cfg(feature = "render")]
impl GifRecorder {
    /// An empty recording.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add the current picture of `env`.
    pub fn capture(&mut self, env: &impl Pictured) {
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
