/*
 * A stand-in for Windows' bcryptprimitives.dll, for running the Windows tests under
 * Wine 8 only, which lacks that DLL. Rust's std (since 1.78) imports ProcessPrng from it
 * to seed its hash maps, so without it no Rust program, and no FMU library, loads.
 *
 * `cargo xtask test` builds this with MinGW into its scratch Wine prefix. It is never
 * packaged: on Windows 10 and later the system's own bcryptprimitives.dll is there.
 *
 * ProcessPrng(data, length) fills `data` with `length` random bytes and always returns
 * TRUE; here the bytes come from RtlGenRandom (advapi32's SystemFunction036), which
 * takes a 32-bit length, so longer requests are filled in pieces.
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    const SIZE_T piece = 1u << 30;
    while (length > 0) {
        ULONG n = (ULONG)(length < piece ? length : piece);
        if (!SystemFunction036(data, n)) {
            /* ProcessPrng cannot fail on Windows; a stand-in that could not fill the
             * buffer must not pretend it did. */
            ExitProcess(70);
        }
        data += n;
        length -= n;
    }
    return TRUE;
}
