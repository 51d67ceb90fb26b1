#!/usr/bin/env python3
"""Submit a measurement as a job (it outlives this connection), watch it, then list the jobs.

    jobs.py /data/image.fits /data/image_anacal.fits [--server 127.0.0.1:50051]

Both paths are on the server, below its allowed roots.
"""
import argparse
import sys

from anacal_client import Client


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("image")
    ap.add_argument("output")
    ap.add_argument("--server", default="127.0.0.1:50051")
    args = ap.parse_args()

    with Client(args.server) as client:
        job = client.submit_job("measure", args.image, server_path=True, server_output_path=args.output)
        print(f"submitted {job['job_id']} ({job['state']})")
        try:
            for state in client.watch_job(job["job_id"]):   # re-attach any time with watch_job(id)
                p = state.get("progress", {})
                print(f"{state['state']}: {p.get('stage', '')} {p.get('done', 0)}/{p.get('total', 0)}")
        except KeyboardInterrupt:
            print(client.cancel_job(job["job_id"])["state"])
            return 130
        final = client.get_job(job["job_id"])
        for j in client.list_jobs():
            print(j["job_id"], j["kind"], j["state"])
    print("results:", ", ".join(final.get("result_location", [])))
    return 0 if final["state"] == "JOB_STATE_SUCCEEDED" else 1


if __name__ == "__main__":
    sys.exit(main())
