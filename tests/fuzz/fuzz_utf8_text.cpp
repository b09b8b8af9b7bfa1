// valid_utf8_text (core/text), the filter every string the daemon puts on D-Bus passes: for any
// bytes, the output is well-formed UTF-8, judged here by a decoder of its own (code points and
// their ranges, not the function's table of lead and second bytes), it is its own fixed point,
// and well-formed input comes back unchanged. is_valid_utf8 agrees with the decoder.
#include "fuzz_support.hpp"

#include "magcald/core/text.hpp"

#include <cstdint>
#include <string>
#include <string_view>

namespace {

using magcald::fuzz::check;

// Decodes each sequence to its code point and refuses overlong forms, surrogates, code points
// above U+10FFFF, stray continuation bytes and sequences cut short.
bool decodes_as_utf8(std::string_view text) {
    std::size_t i = 0;
    while (i < text.size()) {
        const auto lead = static_cast<std::uint8_t>(text[i]);
        if (lead < 0x80) {
            ++i;
            continue;
        }
        std::size_t length = 0;
        std::uint32_t code_point = 0;
        std::uint32_t smallest = 0;
        if ((lead & 0xE0) == 0xC0) {
            length = 2, code_point = lead & 0x1Fu, smallest = 0x80;
        } else if ((lead & 0xF0) == 0xE0) {
            length = 3, code_point = lead & 0x0Fu, smallest = 0x800;
        } else if ((lead & 0xF8) == 0xF0) {
            length = 4, code_point = lead & 0x07u, smallest = 0x10000;
        } else {
            return false;
        }
        if (text.size() - i < length) return false;
        for (std::size_t k = 1; k < length; ++k) {
            const auto next = static_cast<std::uint8_t>(text[i + k]);
            if ((next & 0xC0) != 0x80) return false;
            code_point = (code_point << 6) | (next & 0x3Fu);
        }
        if (code_point < smallest || code_point > 0x10FFFF || (code_point >= 0xD800 && code_point <= 0xDFFF))
            return false;
        i += length;
    }
    return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text = magcald::fuzz::as_text(data, size);
    const std::string out = magcald::valid_utf8_text(text);
    check(decodes_as_utf8(out), "the output is not well-formed UTF-8");
    check(magcald::is_valid_utf8(out), "is_valid_utf8 refuses the output");
    const bool well_formed = decodes_as_utf8(text);
    check(magcald::is_valid_utf8(text) == well_formed, "is_valid_utf8 and the decoder disagree");
    if (well_formed) check(out == text, "well-formed input was changed");
    else check(out.size() > text.size(), "ill-formed input came back without an escape");
    check(magcald::valid_utf8_text(out) == out, "the output is not its own fixed point");
    return 0;
}
