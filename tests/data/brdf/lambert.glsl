// A plain GLSL file: the parameter block sits in a comment.
// ::begin parameters
// color albedo 0.5 0.5 0.5
// ::end parameters
const float PI = 3.14159265358979323846;

vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y)
{
    return dot(N, L) > 0 && dot(N, V) > 0 ? albedo / PI : vec3(0);
}
