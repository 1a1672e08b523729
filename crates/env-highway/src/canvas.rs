//! The drawing operations highway-env's pictures are made of, pixel for pixel as
//! pygame-ce 2.5.8 (the pygame highway-env 1.12.1 installs) performs them: filled and
//! outlined rectangles (`pygame.draw.rect`), Bresenham lines of any width
//! (`pygame.draw.line`), the nearest-neighbour rotation in 16.16 fixed point of
//! `pygame.transform.rotate`, and blits of sprites whose pixels are opaque or fully
//! transparent. Only what `road/graphics.py` and `vehicle/graphics.py` call is here.

/// A pixel of a sprite: RGB and alpha (a `pygame.SRCALPHA` surface).
pub type Rgba = [u8; 4];

/// A rectangle of pixels: its pixels row after row, each of type `P`.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas<P> {
    /// Width \[px\].
    pub width: i32,
    /// Height \[px\].
    pub height: i32,
    /// `width * height` pixels, row after row.
    pub pixels: Vec<P>,
}

impl<P: Copy> Canvas<P> {
    /// A canvas of one colour (an empty size if either side is not positive).
    pub fn new(width: i32, height: i32, fill: P) -> Self {
        let (width, height) = (width.max(0), height.max(0));
        Canvas {
            width,
            height,
            pixels: vec![fill; width as usize * height as usize],
        }
    }

    /// The pixel at column `x`, row `y`, if inside.
    pub fn get(&self, x: i32, y: i32) -> Option<P> {
        self.inside(x, y)
            .then(|| self.pixels[(y * self.width + x) as usize])
    }

    fn inside(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && x < self.width && y < self.height
    }

    /// Paint one pixel; outside pixels are skipped.
    pub fn set(&mut self, x: i32, y: i32, colour: P) {
        if self.inside(x, y) {
            self.pixels[(y * self.width + x) as usize] = colour;
        }
    }

    /// Paint the columns `x1..=x2` (either order) of row `y`, clipped to the canvas.
    fn span(&mut self, x1: i32, x2: i32, y: i32, colour: P) {
        if y < 0 || y >= self.height {
            return;
        }
        let (a, b) = (x1.min(x2).max(0), x1.max(x2).min(self.width - 1));
        for x in a..=b {
            self.pixels[(y * self.width + x) as usize] = colour;
        }
    }

    /// Paint the rows `y1..=y2` (either order) of column `x`, clipped to the canvas.
    fn column(&mut self, x: i32, y1: i32, y2: i32, colour: P) {
        if x < 0 || x >= self.width {
            return;
        }
        for y in y1.min(y2).max(0)..=y1.max(y2).min(self.height - 1) {
            self.pixels[(y * self.width + x) as usize] = colour;
        }
    }

    /// The part of `[x, y, w, h]` inside the canvas as `[x0, y0, x1, y1)`, if any
    /// (`SDL_IntersectRect`: a rectangle with a side of 0 or less is empty).
    fn clip(&self, [x, y, w, h]: [i32; 4]) -> Option<[i32; 4]> {
        if w <= 0 || h <= 0 {
            return None;
        }
        let (x0, y0) = (x.max(0), y.max(0));
        let (x1, y1) = (
            (x as i64 + w as i64).min(self.width as i64) as i32,
            (y as i64 + h as i64).min(self.height as i64) as i32,
        );
        (x0 < x1 && y0 < y1).then_some([x0, y0, x1, y1])
    }

    /// `pygame.draw.rect(surface, colour, (x, y, w, h), width)` without rounded corners:
    /// `width` 0 fills; a positive `width` draws a border of that many pixels inside the
    /// rectangle, or fills it when the border would not leave a hole.
    pub fn rect(&mut self, rect: [i32; 4], colour: P, width: i32) {
        if width < 0 {
            return;
        }
        let Some([cx0, cy0, cx1, cy1]) = self.clip(rect) else {
            return;
        };
        if width > 0 && 2 * width < cx1 - cx0 && 2 * width < cy1 - cy0 {
            let [x, y, w, h] = rect;
            let (x1, y1, x2, y2) = (x, y, x + w - 1, y + h - 1);
            for i in 0..width {
                self.span(x1, x2, y1 + i, colour);
                self.span(x1, x2, y2 - i, colour);
            }
            for i in 0..(y2 - y1) - 2 * width + 1 {
                self.span(x1, x1 + width - 1, y1 + width + i, colour);
                self.span(x2 - width + 1, x2, y1 + width + i, colour);
            }
        } else {
            for y in cy0..cy1 {
                self.span(cx0, cx1 - 1, y, colour);
            }
        }
    }

    /// `pygame.draw.line(surface, colour, a, b, width)`.
    pub fn line(&mut self, a: [i32; 2], b: [i32; 2], colour: P, width: i32) {
        match width {
            ..1 => {}
            1 => self.thin_line(a, b, colour),
            _ => self.wide_line(a, b, colour, width),
        }
    }

    /// A one-pixel line: Bresenham's steps from `a` to `b`, both ends painted.
    fn thin_line(&mut self, [x1, y1]: [i32; 2], [x2, y2]: [i32; 2], colour: P) {
        if y1 == y2 {
            self.span(x1, x2, y1, colour);
            return;
        }
        if x1 == x2 {
            self.column(x1, y1, y2, colour);
            return;
        }
        let mut walk = Walk::new([x1, y1], [x2, y2]);
        while walk.x != x2 || walk.y != y2 {
            self.set(walk.x, walk.y, colour);
            walk.step();
        }
        self.set(x2, y2, colour);
    }

    /// A line `width > 1` pixels thick: Bresenham's steps from `a` to `b`, each painting a
    /// run across the line's main direction (horizontal runs for a steep line, vertical
    /// ones otherwise), `width / 2` pixels on one side and `width / 2` less one for an even
    /// width on the other.
    fn wide_line(&mut self, [x1, y1]: [i32; 2], [x2, y2]: [i32; 2], colour: P, width: i32) {
        let extra = 1 - (width % 2);
        let half = width / 2;
        let steep = (x1 - x2).abs() <= (y1 - y2).abs();
        // The reference's bounding-box rejection, which decides whether anything is drawn.
        let (left, right, top, bottom) = if steep {
            (x1.min(x2) - half, x1.max(x2) + half, y1.min(y2), y1.max(y2))
        } else {
            (x1.min(x2), x1.max(x2), y1.min(y2) - half, y1.max(y2) + half)
        };
        if 0 > right || 0 > bottom || self.width <= left || self.height <= top {
            return;
        }
        if x1 == x2 && y1 == y2 {
            self.span(x1 - half + extra, x1 + half, y1, colour);
            return;
        }
        let mut walk = Walk::new([x1, y1], [x2, y2]);
        // Every step moves along the main direction, so the walk ends after dx + dy + 1
        // steps at most; the bound only guards the loop.
        for _ in 0..=(walk.dx as i64 + walk.dy as i64 + 1) {
            let (x, y) = (walk.x, walk.y);
            if steep {
                if y == y2 + walk.sy {
                    break;
                }
                self.span(x - half + extra, x + half, y, colour);
            } else {
                if x == x2 + walk.sx {
                    break;
                }
                self.column(x, y - half + extra, y + half, colour);
            }
            walk.step();
        }
    }
}

/// Bresenham's walk from one pixel towards another (pygame's `draw_line` steps): the
/// error term decides, at each step, whether x, y or both advance.
struct Walk {
    x: i32,
    y: i32,
    dx: i32,
    dy: i32,
    sx: i32,
    sy: i32,
    err: i32,
}

impl Walk {
    fn new([x1, y1]: [i32; 2], [x2, y2]: [i32; 2]) -> Self {
        let (dx, dy) = ((x2 - x1).abs(), (y2 - y1).abs());
        Walk {
            x: x1,
            y: y1,
            dx,
            dy,
            sx: if x1 < x2 { 1 } else { -1 },
            sy: if y1 < y2 { 1 } else { -1 },
            err: if dx > dy { dx } else { -dy } / 2,
        }
    }

    fn step(&mut self) {
        let e2 = self.err;
        if e2 > -self.dx {
            self.err -= self.dy;
            self.x += self.sx;
        }
        if e2 < self.dy {
            self.err += self.dx;
            self.y += self.sy;
        }
    }
}

impl Canvas<Rgba> {
    /// `pygame.transform.rotate(sprite, angle)`: counter-clockwise by `angle` degrees.
    ///
    /// A multiple of 90 degrees turns the pixels over exactly; any other angle samples
    /// each pixel of the enclosing canvas from the nearest source pixel, stepping in 16.16
    /// fixed point, and fills what falls outside with the top-left pixel made transparent.
    pub fn rotated(&self, angle: f32) -> Canvas<Rgba> {
        if self.width < 1 || self.height < 1 {
            return self.clone();
        }
        let angle = angle as f64;
        if angle % 90.0 == 0.0 {
            return self.quarter_turns(angle as i32);
        }
        let radians = angle * 0.01745329251994329;
        let (sin, cos) = (radians.sin(), radians.cos());
        let (w, h) = (self.width as f64, self.height as f64);
        let (cx, cy, sx, sy) = (cos * w, cos * h, sin * w, sin * h);
        let widest = (cx + sy)
            .abs()
            .max((cx - sy).abs())
            .max((-cx + sy).abs())
            .max((-cx - sy).abs());
        let tallest = (sx + cy)
            .abs()
            .max((sx - cy).abs())
            .max((-sx + cy).abs())
            .max((-sx - cy).abs());
        let (nw, nh) = (widest as i32, tallest as i32);
        let mut background = self.pixels[0];
        background[3] = 0;
        let mut out = Canvas::new(nw, nh, background);
        if nw == 0 || nh == 0 {
            return out;
        }
        let half_height = nh / 2;
        let xd = (self.width - nw) << 15;
        let yd = (self.height - nh) << 15;
        let isin = (sin * 65536.0) as i32;
        let icos = (cos * 65536.0) as i32;
        let ax = (nw << 15).wrapping_sub((cos * (((nw as i64) - 1) << 15) as f64) as i32);
        let ay = (nh << 15).wrapping_sub((sin * (((nw as i64) - 1) << 15) as f64) as i32);
        let xmax = (self.width << 16) - 1;
        let ymax = (self.height << 16) - 1;
        for y in 0..nh {
            let mut dx = ax.wrapping_add(isin.wrapping_mul(half_height - y)) + xd;
            let mut dy = ay.wrapping_sub(icos.wrapping_mul(half_height - y)) + yd;
            for x in 0..nw {
                if dx >= 0 && dy >= 0 && dx <= xmax && dy <= ymax {
                    let p = self.pixels[((dy >> 16) * self.width + (dx >> 16)) as usize];
                    out.pixels[(y * nw + x) as usize] = p;
                }
                dx = dx.wrapping_add(icos);
                dy = dy.wrapping_add(isin);
            }
        }
        out
    }

    /// Whole quarter turns counter-clockwise (`angle` a multiple of 90, in degrees).
    fn quarter_turns(&self, angle: i32) -> Canvas<Rgba> {
        let turns = ((angle / 90) % 4 + 4) % 4;
        let (w, h) = (self.width, self.height);
        let (nw, nh) = if turns % 2 == 0 { (w, h) } else { (h, w) };
        let mut out = Canvas::new(nw, nh, [0; 4]);
        for y in 0..nh {
            for x in 0..nw {
                let (sx, sy) = match turns {
                    0 => (x, y),
                    1 => (w - 1 - y, x),
                    2 => (w - 1 - x, h - 1 - y),
                    _ => (y, h - 1 - x),
                };
                out.pixels[(y * nw + x) as usize] = self.pixels[(sy * w + sx) as usize];
            }
        }
        out
    }
}

impl Canvas<[u8; 3]> {
    /// Draw `sprite` with its top-left corner at `(x, y)`: its opaque pixels replace the
    /// canvas's, its transparent ones leave them (the sprites here have no other alpha).
    pub fn blit(&mut self, sprite: &Canvas<Rgba>, x: i32, y: i32) {
        self.blit_with(sprite, x, y, |c| c);
    }
}

impl<P: Copy> Canvas<P> {
    /// [`Canvas::blit`] onto a canvas of other pixels, each opaque colour becoming
    /// `paint(colour)`.
    pub fn blit_with(
        &mut self,
        sprite: &Canvas<Rgba>,
        x: i32,
        y: i32,
        paint: impl Fn([u8; 3]) -> P,
    ) {
        // A sprite has a few colours, in runs: the last one painted is kept.
        let mut last: Option<([u8; 3], P)> = None;
        for sy in 0..sprite.height {
            for sx in 0..sprite.width {
                let p = sprite.pixels[(sy * sprite.width + sx) as usize];
                if p[3] == 255 {
                    let colour = [p[0], p[1], p[2]];
                    let value = match last {
                        Some((c, v)) if c == colour => v,
                        _ => {
                            let v = paint(colour);
                            last = Some((colour, v));
                            v
                        }
                    };
                    self.set(x + sx, y + sy, value);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn painted<P: Copy + PartialEq>(c: &Canvas<P>, colour: P) -> Vec<(i32, i32)> {
        let mut out = Vec::new();
        for y in 0..c.height {
            for x in 0..c.width {
                if c.get(x, y) == Some(colour) {
                    out.push((x, y));
                }
            }
        }
        out
    }

    #[test]
    fn a_thin_line_takes_bresenham_s_pixels_and_both_ends() {
        let mut c = Canvas::new(8, 8, 0u8);
        c.line([0, 0], [5, 2], 1, 1);
        assert_eq!(
            painted(&c, 1),
            vec![(0, 0), (1, 0), (2, 1), (3, 1), (4, 2), (5, 2)]
        );
    }

    #[test]
    fn a_wide_line_paints_runs_across_its_direction() {
        let mut c = Canvas::new(8, 8, 0u8);
        c.line([1, 3], [4, 3], 1, 3);
        let mut expected = Vec::new();
        for y in 2..=4 {
            for x in 1..=4 {
                expected.push((x, y));
            }
        }
        assert_eq!(painted(&c, 1), expected);
        // An even width loses one pixel on the low side.
        let mut c = Canvas::new(8, 8, 0u8);
        c.line([1, 3], [4, 3], 1, 2);
        assert_eq!(painted(&c, 1).len(), 8);
        assert!(painted(&c, 1).iter().all(|&(_, y)| y == 3 || y == 4));
    }

    #[test]
    fn an_outline_fills_a_rectangle_too_thin_for_a_hole() {
        let mut c = Canvas::new(10, 10, 0u8);
        c.rect([1, 1, 6, 3], 1, 1);
        assert_eq!(painted(&c, 1).len(), 6 + 6 + 2);
        assert_eq!(c.get(3, 2), Some(0));
        let mut c = Canvas::new(10, 10, 0u8);
        c.rect([1, 1, 6, 2], 1, 1);
        assert_eq!(painted(&c, 1).len(), 12);
        // An empty rectangle draws nothing.
        c.rect([0, 0, 0, 5], 2, 0);
        assert!(painted(&c, 2).is_empty());
    }

    #[test]
    fn quarter_turns_move_pixels_exactly_and_other_angles_grow_the_canvas() {
        let mut s = Canvas::new(3, 2, [0u8; 4]);
        s.set(2, 0, [9, 9, 9, 255]);
        let left = s.rotated(90.0);
        assert_eq!((left.width, left.height), (2, 3));
        assert_eq!(left.get(0, 0), Some([9, 9, 9, 255]));
        let half = s.rotated(180.0);
        assert_eq!(half.get(0, 1), Some([9, 9, 9, 255]));
        let tilted = Canvas::new(10, 4, [1, 2, 3, 255]).rotated(30.0);
        assert_eq!((tilted.width, tilted.height), (10, 8));
        assert_eq!(tilted.get(0, 0).map(|p| p[3]), Some(0));
        assert_eq!(tilted.get(5, 4), Some([1, 2, 3, 255]));
    }

    #[test]
    fn a_blit_copies_only_opaque_pixels() {
        let mut c = Canvas::new(4, 4, [0u8; 3]);
        let mut s = Canvas::new(2, 2, [7, 7, 7, 0]);
        s.set(1, 1, [5, 6, 7, 255]);
        c.blit(&s, 2, 2);
        c.blit(&s, -1, -1);
        assert_eq!(painted(&c, [5, 6, 7]), vec![(0, 0), (3, 3)]);
    }
}
