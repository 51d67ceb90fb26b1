#!/usr/bin/env python3
"""Feed a file list to several anacald processes (e.g. one per Slurm task on Unix sockets):
one worker thread per server pulls the next image from a shared queue, so a slow or dead server
never holds back the others; an image whose server became UNAVAILABLE goes back to the queue.
Catalogues are written by the server (server_output_path), existing ones are skipped. The list
has measure-array.sh's format: IMAGE [PSF [NOISE]] per line ("-" for none).

    node_pool_driver.py --list files.txt --out OUT_DIR unix:/tmp/a.sock unix:/tmp/b.sock
"""
import argparse
import os
import queue
import sys
import threading

import grpc

from anacal_client import AnacalError, Client


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--list", required=True, help="file with IMAGE [PSF [NOISE]] per line")
    ap.add_argument("--out", required=True, help="catalogue directory (below an allowed root)")
    ap.add_argument("targets", nargs="+", help="anacald addresses (unix:/path.sock or host:port)")
    args = ap.parse_args(argv)

    with open(args.list) as f:
        rows = [line.split() for line in f if line.strip() and not line.lstrip().startswith("#")]
    bad = [" ".join(r) for r in rows if len(r) > 3]
    if bad:
        print(f"node-pool: lines with more than IMAGE [PSF [NOISE]]: {bad}", file=sys.stderr)
        return 2
    entries = [(r[0], *(None if v == "-" else os.path.abspath(v) for v in (r[1:] + ["-", "-"])[:2])) for r in rows]
    images = [e[0] for e in entries]
    todo: "queue.Queue[tuple]" = queue.Queue()
    for entry in entries:
        image = entry[0]
        out = os.path.join(args.out, os.path.basename(image)[: -len(".fits")] + "_anacal.fits")
        if os.path.exists(out) and os.path.getsize(out) > 0:
            print(f"skip {image} ({out} exists)")
        else:
            todo.put(entry)
    failed, lock, alive = [], threading.Lock(), [len(args.targets)]

    def worker(target: str) -> None:
        with Client(target) as client:
            while True:
                try:
                    entry = todo.get_nowait()
                except queue.Empty:
                    return
                image, psf, noise = entry
                out = os.path.join(os.path.abspath(args.out), os.path.basename(image)[: -len(".fits")] + "_anacal.fits")
                try:
                    client.measure(os.path.abspath(image), psf=psf, noise_image=noise, server_path=True,
                                   server_output_path=out)
                    print(f"{target}: {image} -> {out}", flush=True)
                except AnacalError as err:
                    if err.code() == grpc.StatusCode.UNAVAILABLE:
                        todo.put(entry)  # this server is gone: another one takes the image
                        with lock:
                            alive[0] -= 1
                        print(f"{target}: unavailable ({err}); {alive[0]} server(s) left", file=sys.stderr)
                        return
                    with lock:
                        failed.append(f"{image}: {err}")
                except Exception as err:  # noqa: BLE001 - one bad image must not stop the worker
                    with lock:
                        failed.append(f"{image}: {type(err).__name__}: {err}")

    threads = [threading.Thread(target=worker, args=(t,)) for t in args.targets]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    while not todo.empty():
        failed.append(f"{todo.get()[0]}: not measured")
    for line in failed:
        print(f"failed: {line}", file=sys.stderr)
    print(f"node-pool: {len(images)} images, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
