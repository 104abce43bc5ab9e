// An independent transcription of three.js r187's MeshStandardMaterial GLSL
// (ShaderChunk/lights_physical_fragment, lights_fragment_begin,
// lights_physical_pars_fragment, common, aomap_fragment, lights_pars_begin)
// in double precision, reading the DFG table from three.js's own
// src/renderers/shaders/DFGLUTData.js. Its printed values are pasted as the
// expected values of crates/chiaro/tests/standard_r187.rs.
//
// Run: mkdir -p /tmp/three && (cd /tmp/three && npm install three@0.187)
//      node crates/chiaro/tests/data/r187_standard.mjs [/tmp/three/node_modules/three]
import { readFileSync } from 'node:fs';

const THREE = process.argv[2] ?? '/tmp/three/node_modules/three';
const src = readFileSync(`${THREE}/src/renderers/shaders/DFGLUTData.js`, 'utf8');
const body = src.slice(src.indexOf('Uint16Array( [') + 14, src.indexOf('] );'));
const DATA = [...body.matchAll(/0x[0-9a-f]{4}/g)].map((m) => parseInt(m[0], 16));
if (DATA.length !== 512) throw new Error('unexpected DFG table size');

function half(h) {
	const s = h >> 15 ? -1 : 1, e = (h >> 10) & 31, m = h & 1023;
	return e === 0 ? s * m * 2 ** -24 : s * (1 + m / 1024) * 2 ** (e - 15);
}

// texture2D( dfgLUT, vec2( roughness, dotNV ) ) with LinearFilter, ClampToEdge, 16x16.
function dfgLUT(u, v) {
	const N = 16;
	const cl = (x, a, b) => Math.min(Math.max(x, a), b);
	const tx = cl(cl(u, 0, 1) * N - 0.5, 0, N - 1), ty = cl(cl(v, 0, 1) * N - 0.5, 0, N - 1);
	const x0 = Math.floor(tx), y0 = Math.floor(ty), x1 = Math.min(x0 + 1, N - 1), y1 = Math.min(y0 + 1, N - 1);
	const fx = tx - x0, fy = ty - y0;
	const at = (x, y, c) => half(DATA[2 * (y * N + x) + c]);
	const lerp = (a, b, t) => a * (1 - t) + b * t;
	return [0, 1].map((c) => lerp(lerp(at(x0, y0, c), at(x1, y0, c), fx), lerp(at(x0, y1, c), at(x1, y1, c), fx), fy));
}

const add = (a, b) => a.map((x, i) => x + b[i]);
const sub = (a, b) => a.map((x, i) => x - b[i]);
const mul = (a, b) => a.map((x, i) => x * (typeof b === 'number' ? b : b[i]));
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const norm = (a) => mul(a, 1 / Math.sqrt(dot(a, a)));
const mix = (a, b, t) => a.map((x, i) => x * (1 - t) + b[i] * t);
const sat = (x) => Math.min(Math.max(x, 0), 1);
const v3 = (x) => [x, x, x];
const PI = Math.PI;

function F_Schlick(f0, f90, dotVH) {
	const fresnel = 2 ** ((-5.55473 * dotVH - 6.98316) * dotVH);
	return add(mul(f0, 1 - fresnel), v3(f90 * fresnel));
}
function V_GGX_SmithCorrelated(alpha, dotNL, dotNV) {
	const a2 = alpha * alpha;
	const gv = dotNL * Math.sqrt(a2 + (1 - a2) * dotNV * dotNV);
	const gl = dotNV * Math.sqrt(a2 + (1 - a2) * dotNL * dotNL);
	return 0.5 / Math.max(gv + gl, 1e-6);
}
function D_GGX(alpha, dotNH) {
	const a2 = alpha * alpha;
	const denom = dotNH * dotNH * (a2 - 1) + 1;
	return (a2 / (denom * denom)) / PI;
}
function BRDF_GGX(l, v, n, m) {
	const roughness = Math.max(m.roughness, 0.045);
	const alpha = roughness * roughness;
	const h = norm(add(l, v));
	const dotNL = sat(dot(n, l)), dotNV = sat(dot(n, v)), dotNH = sat(dot(n, h)), dotVH = sat(dot(v, h));
	return mul(F_Schlick(m.specularColorBlended, m.specularF90, dotVH), V_GGX_SmithCorrelated(alpha, dotNL, dotNV) * D_GGX(alpha, dotNH));
}
function computeMultiscattering(fab, specularColor, specularF90) {
	const FssEss = add(mul(specularColor, fab[0]), v3(specularF90 * fab[1]));
	const Ess = fab[0] + fab[1], Ems = 1 - Ess;
	const Favg = specularColor.map((f) => f + (1 - f) * 0.047619);
	const Fms = FssEss.map((x, i) => (x * Favg[i]) / (1 - Ems * Favg[i]));
	return [FssEss, mul(Fms, Ems)];
}
function computeSpecularOcclusion(dotNV, ao, roughness) {
	return sat(Math.pow(dotNV + ao, 2 ** (-16 * roughness - 1)) - 1 + ao);
}

// lights_physical_fragment + lights_fragment_begin (STANDARD, no IOR).
function material({ base, metalness, roughness, geometryRoughness = 0 }, n, v) {
	const m = {
		diffuseColor: base,
		diffuseContribution: mul(base, 1 - metalness),
		metalness,
		roughness: Math.min(Math.max(roughness, 0.045) + geometryRoughness, 1),
		specularColor: v3(0.04),
		specularF90: 1,
	};
	m.specularColorBlended = mix(m.specularColor, base, metalness);
	m.dfg = dfgLUT(m.roughness, sat(dot(n, v)));
	const EssMs = m.dfg[0] + m.dfg[1];
	m.multiScatteringCompensation = add(v3(1), mul(m.specularColorBlended, 1 / EssMs - 1));
	return m;
}

// RE_Direct_Physical for one light of colour `color` from direction `l`.
function direct(m, l, v, n, color) {
	const irradiance = mul(color, sat(dot(n, l)));
	const specular = mul(mul(irradiance, BRDF_GGX(l, v, n, m)), m.multiScatteringCompensation);
	const h = norm(add(l, v));
	const F = F_Schlick(m.specularColor, m.specularF90, sat(dot(v, h)));
	const diffuse = mul(mul(irradiance, mul(m.diffuseContribution, 1 / PI)), sub(v3(1), F));
	return { diffuse, specular };
}

// RE_IndirectDiffuse_Physical + RE_IndirectSpecular_Physical + aomap_fragment.
function indirect(m, n, v, irradiance, iblIrradiance, radiance, ao = 1) {
	let [ss, ms] = computeMultiscattering(m.dfg, m.specularColor, m.specularF90);
	let diffuse = mul(mul(irradiance, mul(m.diffuseContribution, 1 / PI)), sub(sub(v3(1), ss), ms));
	const [ssD, msD] = computeMultiscattering(m.dfg, m.specularColor, m.specularF90);
	const [ssM, msM] = computeMultiscattering(m.dfg, m.diffuseColor, m.specularF90);
	const single = mix(ssD, ssM, m.metalness), multi = mix(msD, msM, m.metalness);
	const cw = mul(iblIrradiance, 1 / PI);
	const specular = add(mul(radiance, single), mul(multi, cw));
	diffuse = add(diffuse, mul(mul(m.diffuseContribution, sub(sub(v3(1), ssD), msD)), cw));
	const so = computeSpecularOcclusion(sat(dot(n, v)), ao, m.roughness);
	return { diffuse: mul(diffuse, ao), specular: mul(specular, ao < 1 ? so : 1) };
}

const fmt = (a) => `[${a.map((x) => x.toPrecision(9)).join(', ')}]`;
function report(name, params, n, v, l, color, irr, ibl, rad, ao = 1) {
	const m = material(params, n, v);
	const d = direct(m, l, v, n, color);
	const i = indirect(m, n, v, irr, ibl, rad, ao);
	console.log(`${name}: dfg ${fmt(m.dfg)} roughness ${m.roughness.toPrecision(9)}`);
	console.log(`  direct diffuse ${fmt(d.diffuse)} specular ${fmt(d.specular)}`);
	console.log(`  indirect diffuse ${fmt(i.diffuse)} specular ${fmt(i.specular)}`);
}

// Unit cases: n = +Z; view and light directions as given (normalised here).
const Z = [0, 0, 1];
report('rough_metal', { base: [0.95, 0.64, 0.32], metalness: 1, roughness: 0.8 }, Z, norm([0, 0.3, 1]), norm([1, 1, 1]),
	[2, 2, 2], [0.3, 0.3, 0.3], [1.2, 1.0, 0.9], [0.5, 0.45, 0.4]);
report('smooth_dielectric', { base: [0.8, 0.1, 0.1], metalness: 0, roughness: 0.1 }, Z, norm([0.3, 0, 1]), norm([-0.3, 0.02, 1]),
	[1, 1, 1], [0.2, 0.25, 0.3], [0.6, 0.7, 0.9], [0.8, 0.9, 1.1], 0.7);
report('grazing', { base: [0.9, 0.9, 0.9], metalness: 0.5, roughness: 0.5 }, Z, norm([0, 1, 0.05]), norm([0, -1, 0.4]),
	[1.5, 1.5, 1.5], [0.1, 0.1, 0.1], [0.5, 0.5, 0.5], [0.7, 0.7, 0.7]);

// Rendered: a unit sphere at the origin, camera at (0, 0, 4) looking at it,
// fov 45°, 64 x 64; pixel (32, 32) centre is (32.5, 32.5). Directional light
// intensity 2 from (1, 1, 2), ambient 0.2, hemisphere sky 0.5 ground 0.1 up +Y.
function sphereNormal(px, py) {
	const W = 64, H = 64, t = Math.tan((45 * PI) / 360);
	const dir = norm([((2 * px) / W - 1) * t, (1 - (2 * py) / H) * t, -1]);
	const o = [0, 0, 4];
	const b = dot(o, dir), c = dot(o, o) - 1;
	const s = -b - Math.sqrt(b * b - c);
	return { n: norm(add(o, mul(dir, s))), v: mul(dir, -1) };
}
const { n, v } = sphereNormal(32.5, 32.5);
const e = 1e-4;
const dx = mul(sub(sphereNormal(32.5 + e, 32.5).n, sphereNormal(32.5 - e, 32.5).n), 1 / (2 * e));
const dy = mul(sub(sphereNormal(32.5, 32.5 + e).n, sphereNormal(32.5, 32.5 - e).n), 1 / (2 * e));
// The camera's view rotation is the identity here.
const geometryRoughness = Math.max(...dx.map((x, i) => Math.max(Math.abs(x), Math.abs(dy[i]))));
const params = { base: [0.95, 0.64, 0.32], metalness: 1, roughness: 0.6, geometryRoughness };
const m = material(params, n, v);
const d = direct(m, norm([1, 1, 2]), v, n, [2, 2, 2]);
const hemi = mix([0.1, 0.1, 0.1], [0.5, 0.5, 0.5], 0.5 * dot(n, [0, 1, 0]) + 0.5);
const i = indirect(m, n, v, add([0.2, 0.2, 0.2], hemi), v3(0), v3(0));
const rgb = add(add(d.diffuse, d.specular), add(i.diffuse, i.specular));
// colorspace_fragment: sRGB transfer, then 8-bit unorm.
const srgb = rgb.map((c) => {
	c = sat(c);
	const s = c <= 0.0031308 ? c * 12.92 : 1.055 * Math.pow(c, 1 / 2.4) - 0.055;
	return Math.round(s * 255);
});
console.log(`sphere_centre: geometryRoughness ${geometryRoughness.toPrecision(9)} linear ${fmt(rgb)} srgb8 [${srgb}]`);

// ---- MeshPhysicalMaterial (IOR + USE_SPECULAR, USE_CLEARCOAT, USE_SHEEN) ----
function D_Charlie(roughness, dotNH) {
	const alpha = roughness * roughness, invAlpha = 1 / alpha;
	const sin2h = Math.max(1 - dotNH * dotNH, 0.0078125);
	return ((2 + invAlpha) * Math.pow(sin2h, invAlpha * 0.5)) / (2 * PI);
}
const V_Neubelt = (dotNV, dotNL) => sat(1 / (4 * (dotNL + dotNV - dotNL * dotNV)));
function BRDF_Sheen(l, v, n, sheenColor, sheenRoughness) {
	const h = norm(add(l, v));
	return mul(sheenColor, D_Charlie(sheenRoughness, sat(dot(n, h))) * V_Neubelt(sat(dot(n, v)), sat(dot(n, l))));
}
function IBLSheenBRDF(n, v, roughness) {
	const dotNV = sat(dot(n, v)), r2 = roughness * roughness, rInv = 1 / (roughness + 0.1);
	const a = -1.9362 + 1.0678 * roughness + 0.4573 * r2 - 0.8469 * rInv;
	const b = -0.6014 + 0.5538 * roughness - 0.467 * r2 - 0.1255 * rInv;
	return sat(Math.exp(a * dotNV + b));
}
const max3 = (c) => Math.max(...c);

function physical(p, n, v, ncc) {
	const m = material(p, n, v);
	const ior = Math.min(Math.max(p.ior, 1), 2.333);
	m.specularF90 = p.specularIntensity * (1 - p.metalness) + 1 * p.metalness;
	const r = ((ior - 1) / (ior + 1)) ** 2;
	m.specularColor = mul(p.specularColor.map((c) => Math.min(r * c, 1)), p.specularIntensity);
	m.specularColorBlended = mix(m.specularColor, p.base, p.metalness);
	const EssMs = m.dfg[0] + m.dfg[1];
	m.multiScatteringCompensation = add(v3(1), mul(m.specularColorBlended, 1 / EssMs - 1));
	m.clearcoat = sat(p.clearcoat);
	m.clearcoatRoughness = Math.min(Math.max(p.clearcoatRoughness, 0.045) + (p.geometryRoughness ?? 0), 1);
	m.sheenColor = p.sheenColor;
	m.sheenRoughness = Math.min(Math.max(p.sheenRoughness, 0.0001), 1);
	m.ncc = ncc;
	return m;
}

function physicalPixel(m, n, v, l, color, irr, ibl, rad, ccRad) {
	// RE_Direct_Physical
	let irradiance = mul(color, sat(dot(n, l)));
	const ccIrradiance = mul(color, sat(dot(m.ncc, l)));
	const ccMat = { specularColorBlended: v3(0.04), specularF90: 1, roughness: m.clearcoatRoughness };
	const ccDirect = mul(ccIrradiance, BRDF_GGX(l, v, m.ncc, ccMat));
	const sheenDirect = mul(irradiance, BRDF_Sheen(l, v, n, m.sheenColor, m.sheenRoughness));
	const comp = 1 - max3(m.sheenColor) * Math.max(IBLSheenBRDF(n, v, m.sheenRoughness), IBLSheenBRDF(n, l, m.sheenRoughness));
	irradiance = mul(irradiance, comp);
	const specular = mul(mul(irradiance, BRDF_GGX(l, v, n, m)), m.multiScatteringCompensation);
	const h = norm(add(l, v));
	const F = F_Schlick(m.specularColor, m.specularF90, sat(dot(v, h)));
	const diffuse = mul(mul(irradiance, mul(m.diffuseContribution, 1 / PI)), sub(v3(1), F));
	// RE_IndirectDiffuse_Physical
	const sheenAlbedo = IBLSheenBRDF(n, v, m.sheenRoughness);
	const sheenComp = 1 - max3(m.sheenColor) * sheenAlbedo;
	let [ss, ms] = computeMultiscattering(m.dfg, m.specularColor, m.specularF90);
	let indDiffuse = mul(mul(mul(irr, mul(m.diffuseContribution, 1 / PI)), sub(sub(v3(1), ss), ms)), sheenComp);
	let sheenIndirect = mul(mul(irr, m.sheenColor), sheenAlbedo / PI);
	// RE_IndirectSpecular_Physical
	const ccDfg = dfgLUT(m.clearcoatRoughness, sat(dot(m.ncc, v)));
	const ccIndirect = mul(ccRad, add(mul(v3(0.04), ccDfg[0]), v3(ccDfg[1])));
	sheenIndirect = add(sheenIndirect, mul(mul(ibl, m.sheenColor), sheenAlbedo / PI));
	const [ssD, msD] = computeMultiscattering(m.dfg, m.specularColor, m.specularF90);
	const [ssM, msM] = computeMultiscattering(m.dfg, m.diffuseColor, m.specularF90);
	const single = mix(ssD, ssM, m.metalness), multi = mix(msD, msM, m.metalness);
	const cw = mul(ibl, 1 / PI);
	const indSpecular = mul(add(mul(rad, single), mul(multi, cw)), sheenComp);
	indDiffuse = add(indDiffuse, mul(mul(mul(m.diffuseContribution, sub(sub(v3(1), ssD), msD)), cw), sheenComp));
	// meshphysical.glsl.js
	let out = add(add(diffuse, specular), add(indDiffuse, indSpecular));
	out = add(out, add(sheenDirect, sheenIndirect));
	const Fcc = F_Schlick(v3(0.04), 1, sat(dot(m.ncc, v)));
	out = add(mul(out, sub(v3(1), mul(Fcc, m.clearcoat))), mul(add(ccDirect, ccIndirect), m.clearcoat));
	return out;
}

{
	const n = Z, v = norm([0.2, 0.1, 1]), l = norm([-0.4, 0.3, 1]), ncc = norm([0.1, -0.05, 1]);
	const cases = {
		ior_specular: { base: [0.2, 0.5, 0.8], metalness: 0.3, roughness: 0.4, ior: 1.8, specularIntensity: 0.7, specularColor: [1, 0.5, 0.25], clearcoat: 0, clearcoatRoughness: 0, sheenColor: [0, 0, 0], sheenRoughness: 1 },
		clearcoat: { base: [0.6, 0.1, 0.1], metalness: 0, roughness: 0.7, ior: 1.5, specularIntensity: 1, specularColor: [1, 1, 1], clearcoat: 0.8, clearcoatRoughness: 0.1, sheenColor: [0, 0, 0], sheenRoughness: 1 },
		sheen: { base: [0.1, 0.1, 0.4], metalness: 0, roughness: 0.9, ior: 1.5, specularIntensity: 1, specularColor: [1, 1, 1], clearcoat: 0, clearcoatRoughness: 0, sheenColor: [0.9, 0.6, 0.3], sheenRoughness: 0.5 },
	};
	for (const [name, p] of Object.entries(cases)) {
		const m = physical(p, n, v, p.clearcoat > 0 ? ncc : n);
		const rgb = physicalPixel(m, n, v, l, [1.5, 1.5, 1.5], [0.2, 0.2, 0.25], [0.8, 0.7, 0.6], [0.5, 0.6, 0.7], [0.9, 0.8, 0.7]);
		console.log(`physical ${name}: ${fmt(rgb)}`);
	}
}

// ---- USE_IRIDESCENCE (iridescence_fragment, lights_fragment_begin) ----
const XYZ_TO_REC709 = [[3.2404542, -0.969266, 0.0556434], [-1.5371385, 1.8760108, -0.2040259], [-0.4985314, 0.041556, 1.0572252]]; // columns
function evalSensitivity(OPD, shift) {
	const phase = 2 * PI * OPD * 1.0e-9;
	const val = [5.4856e-13, 4.4201e-13, 5.2481e-13], pos = [1.681e6, 1.7953e6, 2.2084e6], vr = [4.3278e9, 9.3046e9, 6.6121e9];
	const xyz = [0, 1, 2].map((i) => val[i] * Math.sqrt(2 * PI * vr[i]) * Math.cos(pos[i] * phase + shift[i]) * Math.exp(-phase * phase * vr[i]));
	xyz[0] += 9.747e-14 * Math.sqrt(2 * PI * 4.5282e9) * Math.cos(2.2399e6 * phase + shift[0]) * Math.exp(-4.5282e9 * phase * phase);
	const x = xyz.map((c) => c / 1.0685e-7);
	return [0, 1, 2].map((r) => XYZ_TO_REC709[0][r] * x[0] + XYZ_TO_REC709[1][r] * x[1] + XYZ_TO_REC709[2][r] * x[2]);
}
const smoothstep = (a, b, x) => { const t = sat((x - a) / (b - a)); return t * t * (3 - 2 * t); };
function evalIridescence(outsideIOR, eta2, cosTheta1, thickness, baseF0) {
	const iridescenceIOR = outsideIOR * (1 - smoothstep(0, 0.03, thickness)) + eta2 * smoothstep(0, 0.03, thickness);
	const sinTheta2Sq = (outsideIOR / iridescenceIOR) ** 2 * (1 - cosTheta1 * cosTheta1);
	const cosTheta2Sq = 1 - sinTheta2Sq;
	if (cosTheta2Sq < 0) return v3(1);
	const cosTheta2 = Math.sqrt(cosTheta2Sq);
	const R0 = ((iridescenceIOR - outsideIOR) / (iridescenceIOR + outsideIOR)) ** 2;
	const R12 = F_Schlick([R0], 1, cosTheta1)[0];
	const T121 = 1 - R12;
	const phi12 = iridescenceIOR < outsideIOR ? PI : 0, phi21 = PI - phi12;
	const baseIOR = baseF0.map((f) => { const s = Math.sqrt(Math.min(Math.max(f, 0), 0.9999)); return (1 + s) / (1 - s); });
	const R1 = baseIOR.map((b) => ((b - iridescenceIOR) / (b + iridescenceIOR)) ** 2);
	const R23 = F_Schlick(R1, 1, cosTheta2);
	const phi23 = baseIOR.map((b) => (b < iridescenceIOR ? PI : 0));
	const OPD = 2 * iridescenceIOR * thickness * cosTheta2;
	const phi = phi23.map((p) => phi21 + p);
	const R123 = R23.map((r) => Math.min(Math.max(R12 * r, 1e-5), 0.9999));
	const r123 = R123.map(Math.sqrt);
	const Rs = R23.map((r, i) => (T121 * T121 * r) / (1 - R123[i]));
	let I = Rs.map((r) => R12 + r);
	let Cm = Rs.map((r) => r - T121);
	for (let m = 1; m <= 2; m++) {
		Cm = Cm.map((c, i) => c * r123[i]);
		const Sm = evalSensitivity(m * OPD, phi.map((p) => m * p)).map((s) => 2 * s);
		I = I.map((x, i) => x + Cm[i] * Sm[i]);
	}
	return I.map((x) => Math.max(x, 0));
}
function Schlick_to_F0(f, f90, dotVH) {
	const x = sat(1 - dotVH), x5 = Math.min(Math.max(x * x * x * x * x, 0), 0.9999);
	return f.map((c) => (c - f90 * x5) / (1 - x5));
}
function computeMultiscatteringIridescence(fab, specularColor, specularF90, iridescence, iridescenceF0) {
	return computeMultiscattering(fab, mix(specularColor, iridescenceF0, iridescence), specularF90);
}
{
	const n = Z, v = norm([0.2, 0.1, 1]), l = norm([-0.4, 0.3, 1]);
	const p = { base: [0.7, 0.7, 0.7], metalness: 0.5, roughness: 0.3, iridescence: 1, iridescenceIOR: 1.3, thickness: 400 };
	const m = material(p, n, v);
	const dotNVi = sat(dot(n, v));
	const fD = evalIridescence(1, p.iridescenceIOR, dotNVi, p.thickness, m.specularColor);
	const fM = evalIridescence(1, p.iridescenceIOR, dotNVi, p.thickness, m.diffuseColor);
	const iridescenceFresnel = mix(fD, fM, p.metalness);
	const f0D = Schlick_to_F0(fD, 1, dotNVi), f0M = Schlick_to_F0(fM, 1, dotNVi);
	// Direct: BRDF_GGX with F = mix(F, iridescenceFresnel, iridescence).
	const color = [1.5, 1.5, 1.5];
	const irradiance = mul(color, sat(dot(n, l)));
	const h = norm(add(l, v));
	const roughness = Math.max(m.roughness, 0.045), alpha = roughness * roughness;
	const F = mix(F_Schlick(m.specularColorBlended, 1, sat(dot(v, h))), iridescenceFresnel, p.iridescence);
	const VD = V_GGX_SmithCorrelated(alpha, sat(dot(n, l)), sat(dot(n, v))) * D_GGX(alpha, sat(dot(n, h)));
	const dSpec = mul(mul(irradiance, mul(F, VD)), m.multiScatteringCompensation);
	const Fd = F_Schlick(m.specularColor, 1, sat(dot(v, h)));
	const dDiff = mul(mul(irradiance, mul(m.diffuseContribution, 1 / PI)), sub(v3(1), Fd));
	// Indirect.
	const irr = [0.2, 0.2, 0.25], ibl = [0.8, 0.7, 0.6], rad = [0.5, 0.6, 0.7];
	let [ss, ms] = computeMultiscatteringIridescence(m.dfg, m.specularColor, 1, p.iridescence, f0D);
	let ind = mul(mul(irr, mul(m.diffuseContribution, 1 / PI)), sub(sub(v3(1), ss), ms));
	const [ssD, msD] = computeMultiscatteringIridescence(m.dfg, m.specularColor, 1, p.iridescence, f0D);
	const [ssM, msM] = computeMultiscatteringIridescence(m.dfg, m.diffuseColor, 1, p.iridescence, f0M);
	const single = mix(ssD, ssM, p.metalness), multi = mix(msD, msM, p.metalness);
	const cw = mul(ibl, 1 / PI);
	ind = add(ind, mul(mul(m.diffuseContribution, sub(sub(v3(1), ssD), msD)), cw));
	const indSpec = add(mul(rad, single), mul(multi, cw));
	const rgb = add(add(dDiff, dSpec), add(ind, indSpec));
	console.log(`physical iridescence: fresnel ${fmt(iridescenceFresnel)} pixel ${fmt(rgb)}`);
}
// Head-on film over a 0.04 dielectric (crates/chiaro-io/tests/gltf_physical.rs).
console.log(`iridescence head-on 400 nm: ${fmt(evalIridescence(1, 1.3, 1, 400, v3(0.04)))} 250 nm: ${fmt(evalIridescence(1, 1.3, 1, 250, v3(0.04)))}`);

// ---- USE_ANISOTROPY (lights_physical_fragment, BRDF_GGX, getIBLAnisotropyRadiance) ----
{
	const n = Z, v = norm([0.2, 0.1, 1]), l = norm([-0.4, 0.3, 1]);
	const p = { base: [0.8, 0.6, 0.4], metalness: 0.6, roughness: 0.4 };
	const anisotropy = 0.8, rotation = 0.5;
	const m = material(p, n, v);
	// tbn = identity (T = +X, B = +Y, N = +Z).
	let aV = [anisotropy * Math.cos(rotation), anisotropy * Math.sin(rotation)];
	let a = Math.hypot(aV[0], aV[1]);
	aV = [aV[0] / a, aV[1] / a]; a = sat(a);
	const alphaT = m.roughness ** 2 * (1 - a * a) + 1 * a * a;
	const T = [aV[0], aV[1], 0], B = [-aV[1], aV[0], 0]; // tbn[1] x − tbn[0] y
	const roughness = Math.max(m.roughness, 0.045), alpha = roughness * roughness, aT = Math.max(alphaT, alpha);
	const h = norm(add(l, v));
	const dotNL = sat(dot(n, l)), dotNV = sat(dot(n, v)), dotNH = sat(dot(n, h)), dotVH = sat(dot(v, h));
	const len = (x) => Math.hypot(...x);
	const gv = dotNL * len([aT * dot(T, v), alpha * dot(B, v), dotNV]);
	const gl = dotNV * len([aT * dot(T, l), alpha * dot(B, l), dotNL]);
	const V = 0.5 / Math.max(gv + gl, 1e-6);
	const a2 = aT * alpha;
	const w = [alpha * dot(T, h), aT * dot(B, h), a2 * dotNH];
	const w2 = a2 / dot(w, w);
	const D = (a2 * w2 * w2) / PI;
	const color = [1.5, 1.5, 1.5];
	const irradiance = mul(color, dotNL);
	const dSpec = mul(mul(irradiance, mul(F_Schlick(m.specularColorBlended, 1, dotVH), V * D)), m.multiScatteringCompensation);
	const dDiff = mul(mul(irradiance, mul(m.diffuseContribution, 1 / PI)), sub(v3(1), F_Schlick(m.specularColor, 1, dotVH)));
	const ind = indirect(m, n, v, [0.2, 0.2, 0.25], [0.8, 0.7, 0.6], [0.5, 0.6, 0.7]);
	const rgb = add(add(dDiff, dSpec), add(ind.diffuse, ind.specular));
	const cross = (x, y) => [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
	let bent = norm(cross(cross(B, v), B));
	bent = norm(mix(bent, n, (1 - a * (1 - m.roughness)) ** 4));
	console.log(`physical anisotropy: pixel ${fmt(rgb)} bent normal ${fmt(bent)}`);
}
