//! Checks OBJ text line by line before `tobj` reads it, so that what tobj
//! would accept silently is an error naming the line: non-finite numbers
//! (MikkTSpace hangs on NaN, panics on infinite uvs), face indices past the
//! positions, uvs or normals, and more triangles than a mesh may have.

/// Most triangles one OBJ file may bring (as for every mesh).
pub const MAX_OBJ_TRIANGLES: u64 = chiaro::primitives::MAX_TRIANGLES;

/// Counts of a checked OBJ file.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct ObjCounts {
    pub positions: u64,
    pub uvs: u64,
    pub normals: u64,
    pub triangles: u64,
}

impl ObjCounts {
    /// Bytes the mesh may take once read: tobj's copy and ours, with every
    /// triangle corner possibly its own vertex (position, normal, uv,
    /// tangent: 48 bytes) and index (4 bytes).
    pub fn mesh_bytes(&self) -> u64 {
        let corners = self.triangles * 3;
        2 * corners * (48 + 4) + (self.positions * 12 + self.uvs * 8 + self.normals * 12)
    }
}

/// The numbers of a `v`, `vt` or `vn` statement must be finite; faces must
/// refer to elements the file has; the triangle total must stay within
/// [`MAX_OBJ_TRIANGLES`]. Errors read "line N: ...".
pub fn check_obj_text(text: &str) -> Result<ObjCounts, String> {
    let mut counts = ObjCounts::default();
    // First pass: counts and numbers (faces may, in practice, come first).
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let keyword = words.next().unwrap_or("");
        let count = match keyword {
            "v" => &mut counts.positions,
            "vt" => &mut counts.uvs,
            "vn" => &mut counts.normals,
            "f" => {
                let corners = words.count() as u64;
                // tobj passes a one- or two-corner face on as a partial
                // triangle, which MikkTSpace then indexes past the mesh (found by fuzzing).
                if corners < 3 {
                    return Err(format!("line {}: a face needs at least three corners; this one has {corners}", i + 1));
                }
                counts.triangles += corners.saturating_sub(2);
                if counts.triangles > MAX_OBJ_TRIANGLES {
                    return Err(format!(
                        "line {}: the file has more than {MAX_OBJ_TRIANGLES} triangles (the limit for one mesh)",
                        i + 1
                    ));
                }
                continue;
            }
            _ => continue,
        };
        *count += 1;
        for w in words {
            if let Ok(v) = w.parse::<f32>()
                && !v.is_finite()
            {
                return Err(format!(
                    "line {}: {keyword} has the non-finite value {w}; coordinates must be finite",
                    i + 1
                ));
            }
        }
    }
    // Second pass: face indices (1-based, negative = relative to the end).
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("f") {
            continue;
        }
        let kinds = [(counts.positions, "position"), (counts.uvs, "uv"), (counts.normals, "normal")];
        for corner in words {
            for (slot, field) in corner.split('/').enumerate() {
                let Some(&(total, what)) = kinds.get(slot) else {
                    return Err(format!("line {}: face corner '{corner}' has more than three indices", i + 1));
                };
                if field.is_empty() && slot > 0 {
                    continue;
                }
                let Ok(index) = field.parse::<i64>() else {
                    return Err(format!(
                        "line {}: face corner '{corner}' has a {what} index that is not a number",
                        i + 1
                    ));
                };
                let resolved = if index < 0 { total as i64 + index + 1 } else { index };
                if index == 0 || resolved < 1 || resolved as u64 > total {
                    return Err(format!(
                        "line {}: face refers to {what} {index}, but the file has {total} {what}s",
                        i + 1
                    ));
                }
            }
        }
    }
    Ok(counts)
}

/// Checks MTL text before `tobj` reads it: a colour statement (`Ka`, `Kd`,
/// `Ks`, `Ke`) with fewer than three numbers panics inside tobj 4.0
/// (`parse_float3` unwraps a short array; found by fuzzing). Errors read
/// "line N: ...".
pub fn check_mtl_text(text: &str) -> Result<(), String> {
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(keyword @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() else { continue };
        let found = words.take(3).count();
        if found < 3 {
            return Err(format!("line {}: {keyword} needs three numbers (r g b), found {found}", i + 1));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clean_file_is_counted() {
        let c = check_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n").unwrap();
        assert_eq!(c, ObjCounts { positions: 4, uvs: 0, normals: 1, triangles: 2 });
        assert!(check_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n").is_ok());
    }

    #[test]
    fn bad_lines_are_named() {
        let e = check_obj_text("v 0 0 0\nv inf 0 0\n").unwrap_err();
        assert_eq!(e, "line 2: v has the non-finite value inf; coordinates must be finite");
        let e = check_obj_text("vt 0 NaN\n").unwrap_err();
        assert!(e.starts_with("line 1: vt has the non-finite value NaN"), "{e}");
        let e = check_obj_text("vn 1e39 0 0\n").unwrap_err();
        assert!(e.starts_with("line 1: vn has the non-finite value 1e39"), "{e}");
        let e = check_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//5\n").unwrap_err();
        assert_eq!(e, "line 5: face refers to normal 5, but the file has 1 normals");
        let e = check_obj_text("v 0 0 0\nf 1 2 3\n").unwrap_err();
        assert_eq!(e, "line 2: face refers to position 2, but the file has 1 positions");
        let e = check_obj_text("v 0 0 0\nvt 0 0\nf 1/2 1/1 1/1\n").unwrap_err();
        assert!(e.contains("uv 2, but the file has 1 uvs"), "{e}");
        let e = check_obj_text("v 0 0 0\nf 1 -4 1\n").unwrap_err();
        assert!(e.contains("position -4"), "{e}");
    }

    #[test]
    fn faces_with_fewer_than_three_corners_are_named() {
        let e = check_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1\n").unwrap_err();
        assert_eq!(e, "line 5: a face needs at least three corners; this one has 1");
        let e = check_obj_text("v 0 0 0\nv 1 0 0\nf 1 2\n").unwrap_err();
        assert_eq!(e, "line 3: a face needs at least three corners; this one has 2");
    }

    #[test]
    fn short_mtl_colours_are_named() {
        assert!(check_mtl_text("newmtl a\nKd 1 0.5 0\nKs 1 1 1 extra\n").is_ok());
        assert_eq!(
            check_mtl_text("newmtl a\nKa 0.1 0.1\n").unwrap_err(),
            "line 2: Ka needs three numbers (r g b), found 2"
        );
        assert_eq!(check_mtl_text("Ke\n").unwrap_err(), "line 1: Ke needs three numbers (r g b), found 0");
    }
}
