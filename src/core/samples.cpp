#include "magcald/core/samples.hpp"

namespace magcald {

std::string_view face_name(Face face) {
    switch (face) {
        case Face::PlusX: return "+x";
        case Face::MinusX: return "-x";
        case Face::PlusY: return "+y";
        case Face::MinusY: return "-y";
        case Face::PlusZ: return "+z";
        case Face::MinusZ: return "-z";
    }
    return "?";
}

std::optional<Face> parse_face(std::string_view text) {
    for (Face face : kAllFaces) {
        if (text == face_name(face)) return face;
    }
    // A bare axis letter means its positive face, as people tend to write it.
    if (text == "x") return Face::PlusX;
    if (text == "y") return Face::PlusY;
    if (text == "z") return Face::PlusZ;
    return std::nullopt;
}

int face_axis(Face face) {
    switch (face) {
        case Face::PlusX:
        case Face::MinusX: return 0;
        case Face::PlusY:
        case Face::MinusY: return 1;
        case Face::PlusZ:
        case Face::MinusZ: return 2;
    }
    return 0;
}

int face_sign(Face face) {
    switch (face) {
        case Face::PlusX:
        case Face::PlusY:
        case Face::PlusZ: return +1;
        case Face::MinusX:
        case Face::MinusY:
        case Face::MinusZ: return -1;
    }
    return +1;
}

}  // namespace magcald
