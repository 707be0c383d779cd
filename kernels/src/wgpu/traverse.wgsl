// Traversal of one block's compressed wide BVH (obvhs's CwBvh) for a batch of rays, one thread
// per ray: closest hit, or any hit where the pipeline overrides ANY_HIT.
//
// The traversal order, the node test and the triangle test follow obvhs 0.4's `traverse!` macro,
// `CwBvhNode::intersect_ray_simd` and `Triangle::intersect` step for step, so that hits and work
// counts agree with the CPU kernel (`kernels/src/cpu.rs`).

// `KernelRay`, 32 bytes.
struct Ray {
    origin: vec3<f32>,
    tmin: f32,
    direction: vec3<f32>,
    tmax: f32,
}

// `KernelHit`, 16 bytes.
struct Hit {
    t: f32,
    triangle: u32,
    nodes: u32,
    triangles: u32,
}

// obvhs's `Triangle` (3 x Vec3A), 48 bytes; `w` is padding.
struct Triangle {
    v0: vec4<f32>,
    v1: vec4<f32>,
    v2: vec4<f32>,
}

// `DispatchParams`, 16 bytes. `infinity` comes from the host: WGSL has no infinite literal.
struct Params {
    ray_count: u32,
    threads_per_row: u32,
    infinity: f32,
    pad: u32,
}

// One obvhs `CwBvhNode` (80 bytes) as five 16-byte loads:
// d0 = p.xyz, e[0..3] | imask << 24; d1 = child_base_idx, primitive_base_idx, child_meta[0..4],
// child_meta[4..8]; d2, d3, d4 = child_min[0..4], child_min[4..8], child_max[0..4],
// child_max[4..8] of x, y and z.
struct Node {
    d0: vec4<u32>,
    d1: vec4<u32>,
    d2: vec4<u32>,
    d3: vec4<u32>,
    d4: vec4<u32>,
}

const WORKGROUP_SIZE: u32 = 64u;
// obvhs's TRAVERSAL_STACK_SIZE, so that even an overflowing stack behaves as on the CPU.
const STACK_SIZE: u32 = 32u;
const NO_HIT: u32 = 0xffffffffu;
// obvhs's cwbvh::node::EPSILON: child boxes are entered no nearer than this.
const NODE_EPSILON: f32 = 0.0001;
// f32::EPSILON and its inverse, for obvhs's `safe_inverse`.
const DIRECTION_EPSILON: f32 = 1.1920929e-7;
const INVERSE_EPSILON: f32 = 8388608.0;
const SIGN_BIT: u32 = 0x80000000u;

override ANY_HIT: bool = false;

@group(0) @binding(0) var<storage, read> nodes: array<Node>;
@group(0) @binding(1) var<storage, read> triangles: array<Triangle>;
@group(0) @binding(2) var<storage, read> rays: array<Ray>;
@group(0) @binding(3) var<storage, read_write> hits: array<Hit>;
@group(0) @binding(4) var<uniform> params: Params;

// Traversal stacks live in workgroup memory, interleaved by lane so that lanes touching the
// same depth hit different banks; function-scope arrays indexed at run time spill to slow memory.
var<workgroup> stack: array<vec2<u32>, STACK_SIZE * WORKGROUP_SIZE>;

// Returns 1 / x, or +-1 / f32::EPSILON where |x| <= f32::EPSILON, as obvhs's `safe_inverse`
// (whose `signum` sends -0.0 to -1.0).
fn safe_inverse(x: f32) -> f32 {
    let sign = select(1.0, -1.0, (bitcast<u32>(x) & SIGN_BIT) != 0u);
    return select(1.0 / x, sign * INVERSE_EPSILON, abs(x) <= DIRECTION_EPSILON);
}

// Returns the bit mask of the children of `node` whose boxes the ray enters within
// [NODE_EPSILON, tmax]: inner children in the high byte at their traversal priority, leaves'
// triangles in the low 24 bits (obvhs's `CwBvhNode::intersect_ray`).
fn intersect_node(node: Node, origin: vec3<f32>, inv_direction: vec3<f32>, negative: vec3<bool>,
                  oct_inv4: u32, tmax: f32) -> u32 {
    let p = bitcast<vec3<f32>>(node.d0.xyz);
    let e = (vec3<u32>(node.d0.w) >> vec3<u32>(0u, 8u, 16u)) & vec3<u32>(0xffu);
    let extent = bitcast<vec3<f32>>(e << vec3<u32>(23u));
    let adjusted_inv_direction = extent * inv_direction;
    let adjusted_origin = (p - origin) * inv_direction;
    var hit_mask = 0u;
    for (var half = 0u; half < 2u; half += 1u) {
        let meta4 = node.d1[2u + half];
        // Inner children have meta in [24, 32): both bits 3 and 4 set, never so for leaves.
        let is_inner4 = (meta4 & (meta4 << 1u)) & 0x10101010u;
        let inner_mask4 = (is_inner4 >> 4u) * 0xffu;
        let bit_index4 = (meta4 ^ (oct_inv4 & inner_mask4)) & 0x1f1f1f1fu;
        let child_bits4 = (meta4 >> 5u) & 0x07070707u;
        let lo = vec3<u32>(node.d2[half], node.d3[half], node.d4[half]);
        let hi = vec3<u32>(node.d2[2u + half], node.d3[2u + half], node.d4[2u + half]);
        let near4 = select(lo, hi, negative);
        let far4 = select(hi, lo, negative);
        for (var j = 0u; j < 4u; j += 1u) {
            let shift = vec3<u32>(8u * j);
            let near = vec3<f32>((near4 >> shift) & vec3<u32>(0xffu)) * adjusted_inv_direction + adjusted_origin;
            let far = vec3<f32>((far4 >> shift) & vec3<u32>(0xffu)) * adjusted_inv_direction + adjusted_origin;
            let entry = max(max(near.x, max(near.y, near.z)), NODE_EPSILON);
            let exit = min(min(far.x, min(far.y, far.z)), tmax);
            if entry <= exit {
                let child_bits = (child_bits4 >> (8u * j)) & 0xffu;
                let bit_index = (bit_index4 >> (8u * j)) & 0xffu;
                hit_mask |= child_bits << bit_index;
            }
        }
    }
    return hit_mask;
}

// Returns the distance at which the ray hits `tri` within [tmin, tmax], or infinity
// (obvhs's Möller-Trumbore `Triangle::intersect`, same operations in the same order).
fn intersect_triangle(tri: Triangle, origin: vec3<f32>, direction: vec3<f32>, tmin: f32, tmax: f32) -> f32 {
    let v0 = tri.v0.xyz;
    let e1 = v0 - tri.v1.xyz;
    let e2 = tri.v2.xyz - v0;
    let n = cross(e1, e2);
    let c = v0 - origin;
    let r = cross(direction, c);
    let inv_det = 1.0 / dot(n, direction);
    let u = dot(r, e2) * inv_det;
    let v = dot(r, e1) * inv_det;
    let w = 1.0 - u - v;
    // Rejects negative barycentrics, -0.0 included, as obvhs does.
    let signs = bitcast<u32>(u) | bitcast<u32>(v) | bitcast<u32>(w);
    if inv_det != 0.0 && (signs & SIGN_BIT) == 0u {
        let t = dot(n, c) * inv_det;
        if t >= tmin && t <= tmax {
            return t;
        }
    }
    return params.infinity;
}

// Pushes a node group on this lane's stack; a full stack overwrites its top entry, as obvhs's
// `StackStack` does.
fn push(lane: u32, depth: ptr<function, u32>, group: vec2<u32>) {
    stack[*depth * WORKGROUP_SIZE + lane] = group;
    *depth = min(*depth + 1u, STACK_SIZE - 1u);
}

// Traverses the block for one ray and returns its hit with its work counts.
fn trace(ray: Ray, lane: u32) -> Hit {
    let inv_direction = vec3<f32>(safe_inverse(ray.direction.x), safe_inverse(ray.direction.y),
                                  safe_inverse(ray.direction.z));
    let negative = ray.direction < vec3<f32>(0.0);
    let oct_inv4 = select(0x04040404u, 0u, negative.x) | select(0x02020202u, 0u, negative.y)
        | select(0x01010101u, 0u, negative.z);
    let tmin = ray.tmin;
    var tmax = ray.tmax;
    var hit = Hit(params.infinity, NO_HIT, 0u, 0u);
    // The root is the only child of a virtual group: node 0 at the top priority bit.
    var current = vec2<u32>(0u, 0x80000000u);
    var primitives = vec2<u32>(0u, 0u);
    var depth = 0u;
    loop {
        while primitives.y != 0u {
            let local = firstLeadingBit(primitives.y);
            primitives.y &= ~(1u << local);
            let id = primitives.x + local;
            hit.triangles += 1u;
            let t = intersect_triangle(triangles[id], ray.origin, ray.direction, tmin, tmax);
            if ANY_HIT {
                // A miss is infinity, which `t <= tmax` would accept for a sun's unbounded ray.
                if t != params.infinity {
                    hit.t = t;
                    hit.triangle = id;
                    return hit;
                }
            } else if t < tmax {
                hit.t = t;
                hit.triangle = id;
                tmax = t;
            }
        }
        if (current.y & 0xff000000u) != 0u {
            let hits_imask = current.y;
            let offset = firstLeadingBit(hits_imask);
            current.y &= ~(1u << offset);
            if (current.y & 0xff000000u) != 0u {
                push(lane, &depth, current);
            }
            let slot = (offset - 24u) ^ (oct_inv4 & 0xffu);
            let relative = countOneBits(hits_imask & ~(0xffffffffu << slot));
            let node = nodes[current.x + relative];
            hit.nodes += 1u;
            let hit_mask = intersect_node(node, ray.origin, inv_direction, negative, oct_inv4, tmax);
            current = vec2<u32>(node.d1.x, (hit_mask & 0xff000000u) | (node.d0.w >> 24u));
            primitives = vec2<u32>(node.d1.y, hit_mask & 0x00ffffffu);
        } else {
            current = vec2<u32>(0u, 0u);
        }
        if primitives.y == 0u && (current.y & 0xff000000u) == 0u {
            if depth == 0u {
                break;
            }
            depth -= 1u;
            current = stack[depth * WORKGROUP_SIZE + lane];
        }
    }
    return hit;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let index = id.y * params.threads_per_row + id.x;
    if index < params.ray_count {
        hits[index] = trace(rays[index], lane);
    }
}
