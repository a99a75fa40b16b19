/* Test-only stand-in for bcryptprimitives.dll, which Windows 10 and later have and
 * wine 8 lacks: Rust's standard library (1.78+) imports ProcessPrng from it. This
 * one fills the buffer with advapi32's RtlGenRandom (SystemFunction036). Built by
 * tests/test_platforms.py with mingw-w64 and found through WINEPATH; it is never
 * put into an FMU.
 *   x86_64-w64-mingw32-gcc -shared bcryptprimitives_shim.c -ladvapi32 -o bcryptprimitives.dll */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG chunk = len > 0x40000000u ? 0x40000000u : (ULONG)len;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        len -= chunk;
    }
    return TRUE;
}
