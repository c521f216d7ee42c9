/* What the win64 DLL takes from no C runtime library of its own (no physics here).
 *
 * build.py links the Windows DLL without MinGW's C runtime (crt2, libmingw32,
 * libmingwex): zig would build that runtime from source at the first Windows
 * link, about 90 s of one core, for a DLL that uses none of its start-up code.
 * The DLL links zig's compiler_rt (memcpy, memset, the kernels' sin, cos,
 * exp, log, ...: the same objects as before) and import libraries of the
 * Universal CRT for the functions build.WIN64_IMPORTS lists (malloc, atan2,
 * hypot, pow, ...).  This file gives the two pieces the runtime gave:
 *
 * - the DLL entry point: nothing to set up (the UCRT initializes itself in its
 *   own DLL; the glue has no constructors, destructors or thread-local data);
 * - snprintf and vsnprintf over the UCRT's __stdio_common_vsprintf, with the
 *   options of MinGW's own ucrt_snprintf.c / ucrt_vsnprintf.c (C99 return
 *   value and truncation, standard rounding), so the messages are the same.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <windows.h>

BOOL WINAPI DllMainCRTStartup(HINSTANCE instance, DWORD reason, LPVOID reserved) {
    (void)instance;
    (void)reason;
    (void)reserved;
    return TRUE;
}

/* the name zig 0.14-0.16 give the entry point (0.17: the one above) */
BOOL WINAPI _DllMainCRTStartup(HINSTANCE instance, DWORD reason, LPVOID reserved) {
    return DllMainCRTStartup(instance, reason, reserved);
}

/* MinGW's printf options (ucrt___local_stdio_printf_options.c; the headers of zig 0.14 and later) */
static const unsigned __int64 PRINTF_OPTIONS =
    _CRT_INTERNAL_PRINTF_LEGACY_WIDE_SPECIFIERS | _CRT_INTERNAL_PRINTF_STANDARD_ROUNDING;

int __cdecl vsnprintf(char *restrict buffer, size_t size, const char *restrict format, va_list args) {
    return __stdio_common_vsprintf(PRINTF_OPTIONS | _CRT_INTERNAL_PRINTF_STANDARD_SNPRINTF_BEHAVIOR, buffer, size,
                                   format, NULL, args);
}

int __cdecl snprintf(char *restrict buffer, size_t size, const char *restrict format, ...) {
    va_list args;
    int n;
    va_start(args, format);
    n = vsnprintf(buffer, size, format, args);
    va_end(args);
    return n;
}
