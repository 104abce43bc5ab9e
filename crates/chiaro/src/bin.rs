//! Bin stage: sorts triangles into screen tiles, keeping submission order in each
//! tile's list so every tile can be rasterized independently and identically.

use crate::setup::RasterTriangle;

/// Tile edge in pixels. 64x64 keeps a tile's visibility buffer in L2 even at 16x MSAA.
pub const TILE_SIZE: u32 = 64;

pub struct Bins {
    pub tiles_x: u32,
    /// Per tile (row-major), the indices of the triangles touching it, in order.
    pub lists: Vec<Vec<u32>>,
}

impl Bins {
    pub fn tile_count(&self) -> usize {
        self.lists.len()
    }
}

/// Triangles per binning job; each job makes partial tile lists.
const CHUNK: usize = 16 * 1024;

/// Puts each triangle in every tile its bounding box touches. Chunks of
/// triangles are binned in parallel and each tile's partial lists are joined
/// in chunk order, so every list stays in submission order.
pub fn bin_triangles(triangles: &[RasterTriangle], width: u32, height: u32) -> Bins {
    use rayon::prelude::*;
    let tiles_x = width.div_ceil(TILE_SIZE);
    let tiles_y = height.div_ceil(TILE_SIZE);
    let tile_count = (tiles_x * tiles_y) as usize;
    let bin_chunk = |first: usize, chunk: &[RasterTriangle]| {
        let mut lists = vec![Vec::new(); tile_count];
        for (k, t) in chunk.iter().enumerate() {
            let tx0 = t.min_x as u32 / TILE_SIZE;
            let tx1 = t.max_x as u32 / TILE_SIZE;
            let ty0 = t.min_y as u32 / TILE_SIZE;
            let ty1 = t.max_y as u32 / TILE_SIZE;
            for ty in ty0..=ty1 {
                for tx in tx0..=tx1 {
                    lists[(ty * tiles_x + tx) as usize].push((first + k) as u32);
                }
            }
        }
        lists
    };
    if triangles.len() <= CHUNK {
        return Bins { tiles_x, lists: bin_chunk(0, triangles) };
    }
    let partial: Vec<Vec<Vec<u32>>> =
        triangles.par_chunks(CHUNK).enumerate().map(|(i, chunk)| bin_chunk(i * CHUNK, chunk)).collect();
    let lists = (0..tile_count)
        .into_par_iter()
        .map(|tile| {
            let mut list = Vec::with_capacity(partial.iter().map(|p| p[tile].len()).sum());
            for p in &partial {
                list.extend_from_slice(&p[tile]);
            }
            list
        })
        .collect();
    Bins { tiles_x, lists }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(min_x: i32, min_y: i32, max_x: i32, max_y: i32) -> RasterTriangle {
        RasterTriangle { x: [0; 3], y: [0; 3], min_x, min_y, max_x, max_y, depth_plane: [0.0; 3] }
    }

    #[test]
    fn lists_keep_submission_order_across_chunks() {
        // More than one chunk, each triangle in a pseudo-random tile range.
        let (w, h) = (300, 200);
        let triangles: Vec<_> = (0..3 * CHUNK as i32 + 17)
            .map(|i| {
                let x = (i * 37) % w;
                let y = (i * 53) % h;
                tri(x, y, (x + i % 90).min(w - 1), (y + i % 70).min(h - 1))
            })
            .collect();
        let bins = bin_triangles(&triangles, w as u32, h as u32);
        let mut expected = vec![Vec::new(); bins.tile_count()];
        for (i, t) in triangles.iter().enumerate() {
            for ty in t.min_y as u32 / TILE_SIZE..=t.max_y as u32 / TILE_SIZE {
                for tx in t.min_x as u32 / TILE_SIZE..=t.max_x as u32 / TILE_SIZE {
                    expected[(ty * bins.tiles_x + tx) as usize].push(i as u32);
                }
            }
        }
        assert_eq!(bins.lists, expected);
    }
}
