# The datasets slamkit knows by name. `spec` is what an experiment file may also write inline;
# the rest is provenance. CARMEN paths are relative to the data path (SLAMKIT_DATA or
# --data-path, default ../shared/data beside the checkout); the files are never copied here.

intel:
  description: Intel Research Lab, Seattle; 910 scans, 180 beams, 500 m
  origin: Radish / Freiburg corrected CARMEN logs (Stachniss et al.), via acschaefer/ple data/carmen
  citation: Howard & Roy, The Robotics Data Set Repository (Radish), 2003; corrected log by C. Stachniss
  spec: {source: carmen, path: carmen/intel-corrected.log.gz,
         sha256: 71bef16e9926506cf7417995ef35ace09dbd5de067fd042a3aab85188b5480dc}
aces:
  description: ACES building, UT Austin; 440 scans, 180 beams, 323 m
  origin: Radish / Freiburg corrected CARMEN logs (Stachniss et al.), via acschaefer/ple data/carmen
  citation: Howard & Roy, Radish, 2003; log by P. Beeson, corrected by C. Stachniss
  spec: {source: carmen, path: carmen/aces-corrected.log.gz,
         sha256: 5434d44384166250608a64d3a8c32de84512f82c46cb60a2657f138592024569}
freiburg-079:
  description: Univ. Freiburg building 079 (AI lab); 4791 scans, 360 beams, 422 m
  origin: Freiburg/Bonn 2D laser datasets (Stachniss et al.), via acschaefer/ple data/carmen
  citation: Stachniss et al., Freiburg 2D laser datasets; corrected log by C. Stachniss
  spec: {source: carmen, path: carmen/freiburg-079-corrected.log.gz,
         sha256: 0631d30baf4b9d1d209af47da9096e876e1b4cb3d5a2d68ef9c39c5a2360a466}
fhw:
  description: FHW museum; 488 scans, 180 beams, 406 m
  origin: Freiburg/Bonn 2D laser datasets (Stachniss et al.), via acschaefer/ple data/carmen
  citation: Stachniss et al., Freiburg 2D laser datasets; corrected log by C. Stachniss
  spec: {source: carmen, path: carmen/fhw-corrected.log.gz,
         sha256: 4233abbfbc15baaddc730aceb3482dc660b25c9d5757005fff97a3fe083595b8}
freiburg-101:
  description: Univ. Freiburg building 101; 292 scans, 360 beams, 211 m
  origin: Freiburg/Bonn 2D laser datasets (Stachniss et al.), via acschaefer/ple data/carmen
  citation: Stachniss et al., Freiburg 2D laser datasets; corrected log by C. Stachniss
  spec: {source: carmen, path: carmen/freiburg-101-corrected.log.gz,
         sha256: 7792de88bcb050f8edba92914aea75e8ec2fb73b483c01903bd2753aa655e982}
edmonton:
  description: Edmonton convention centre; 340 scans, 180 beams, 324 m
  origin: Radish / Freiburg corrected CARMEN logs (Stachniss et al.), via acschaefer/ple data/carmen
  citation: Howard & Roy, Radish, 2003; log by N. Roy, corrected by C. Stachniss
  spec: {source: carmen, path: carmen/edmonton-corrected.log.gz,
         sha256: 96599a91e0cc9cb2570dbb92f92bbdf1e3a405b16aa99f6d3ce1a703011befdb}

office-loop:
  description: Simulated office floor with a loop corridor and rooms (exact ground truth)
  origin: slamkit built-in simulator (toolkit.sim)
  citation: slamkit
  spec: {source: simulated, world: office-loop, seed: 1}
long-corridor:
  description: Simulated long corridor with one large loop (exact ground truth)
  origin: slamkit built-in simulator (toolkit.sim)
  citation: slamkit
  spec: {source: simulated, world: long-corridor, seed: 1}

victoria-park:
  description: Victoria Park, Sydney; tree-trunk landmarks and odometry, no scans, no ground truth; the reference is the gtsam batch solution (LM over odometry and landmark sightings), not ground truth
  origin: gtsam wheel, gtsam/Data/victoria_park.txt; reference by toolkit.landmarks.smoother
  citation: Guivant & Nebot, Optimization of the simultaneous localization and map-building algorithm for real-time implementation, IEEE TRA 17(3), 2001
  spec: {source: gtsam, file: victoria_park.txt, reference: smoothed}
w100:
  description: Manhattan-world 2D pose graph, 100 poses (TORO format with EQUIV lines)
  origin: gtsam wheel, gtsam/Data/w100.graph
  citation: Olson, Leonard & Teller, Fast iterative alignment of pose graphs with poor initial estimates, ICRA 2006
  spec: {source: gtsam, file: w100.graph}
w10000:
  description: Manhattan-world 2D pose graph, 10,000 poses (TORO format with EQUIV lines)
  origin: gtsam wheel, gtsam/Data/w10000.graph
  citation: Olson, Leonard & Teller, ICRA 2006
  spec: {source: gtsam, file: w10000.graph}
