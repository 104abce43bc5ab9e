//! Bin stage: sorts triangles into screen tiles, keeping submission order in each
//! tile's list so every tile can be rasterized independently and identically.

use crate::setup::RasterTriangle;

/// Tile edge in pixels. 64x64 keeps a tile's visibility buffer in L2 even at 16x MSAA.
pub const TILE_SIZE: u32 = 64;

pub struct Bins {
    pub tiles_x: u32,
    pub tiles_y: u32,
    /// Per tile (row-major), the indices of the triangles touching it, in order.
    pub lists: Vec<Vec<u32>>,
}

impl Bins {
    pub fn tile_count(&self) -> usize {
        self.lists.len()
    }
}

/// Puts each triangle in every tile its bounding box touches.
pub fn bin_triangles(triangles: &[RasterTriangle], width: u32, height: u32) -> Bins {
    let tiles_x = width.div_ceil(TILE_SIZE);
    let tiles_y = height.div_ceil(TILE_SIZE);
    let mut lists = vec![Vec::new(); (tiles_x * tiles_y) as usize];
    for (index, t) in triangles.iter().enumerate() {
        let tx0 = t.min_x as u32 / TILE_SIZE;
        let tx1 = t.max_x as u32 / TILE_SIZE;
        let ty0 = t.min_y as u32 / TILE_SIZE;
        let ty1 = t.max_y as u32 / TILE_SIZE;
        for ty in ty0..=ty1 {
            for tx in tx0..=tx1 {
                lists[(ty * tiles_x + tx) as usize].push(index as u32);
            }
        }
    }
    Bins { tiles_x, tiles_y, lists }
}
