# coral-server configuration (keys: docs/service.md). Relative paths are relative to the
# working directory coral-server is started from (the repository root in the README).
server_id: coral-server
dds:
  domain: 0
  topic_prefix: coral            # topics coral/scan, coral/camera, coral/recognize/{request,reply}, ...
  transport: shm+udp             # shm+udp | shm | udp (udp across hosts or network namespaces)
  shm_segment_mb: 32             # megabyte scans need a large segment (FACTS.md section 5)
  shm_max_message_mb: 4
  udp_buffer_mb: 4               # socket buffers; net.core.rmem_max must allow this
  udp_interfaces: []             # addresses UDP may use; empty = all
  initial_peers: []              # unicast discovery peers when multicast is unavailable
  profiles_xml: ""               # a Fast DDS XML file (configs/dds/*.xml) replaces the above
  participant_profile: ""
model: models/coral-lite.coral
model_threads: 1                 # libtorch intra-op threads per worker call (0 = its default); with
                                 # worker_threads 2 one query per core (bench/README.md)
model_precision: auto            # auto | fp32 | bf16 | int8: bf16 = convolutions and MLP in bfloat16
                                 # (CPUs with avx512_bf16); int8 = as bf16, convolutions in int8 (also
                                 # avx512_vnni); checked against fp32 at start-up, docs/net.md; auto =
                                 # bf16 where the CPU has it and the check passes, else fp32 (key absent: fp32)
map: ""                          # loaded at start-up; remote LOAD/SAVE go through allowed_map_dirs
map_max_bytes: 17179869184       # 16 GiB: a larger map or index file is refused, never read
allowed_map_dirs: [maps]
map_operations: [load, save, add_current, info]
index:
  kind: auto                     # auto (linear, the inverted file from auto_flann_min_places on) |
  auto_flann_min_places: 20000   # linear | ivf | kmeans | kdtree (docs/map.md)
  ivf_lists: 0                   # inverted-file cells; 0 = 2 sqrt(places)
  ivf_probes: 8                  # cells scanned per query (16 for maps of about 300k places and
                                 # more: 0.998 agreement at 1M real places, bench/README.md)
  ivf_cells: bf16                # fp32 | bf16: the cells' descriptors in bfloat16, half the bytes a
                                 # query reads (docs/map.md; key absent: fp32)
  checks: 1024                   # FLANN kmeans / kdtree only
elevation:                       # common/elevation (docs/elevation.md); the image window (rows, cols,
  image: {}                      # cell_size_m, forward) always comes from the model file
queue:
  worker_threads: 2              # recognition workers, each a batched network call + verification
  max_batch: 4                   # queued requests embedded together in one call
  capacity: 32                   # beyond this many waiting requests: OVERLOADED
  default_deadline_ms: 2000
  max_deadline_ms: 60000
  sync_wait_ms: 500              # longest wait for a robot's just-published scan (read-your-writes)
  map_op_capacity: 16
  admission: true                # OVERLOADED at once when the expected wait exceeds the deadline
  camera_ahead: true             # the network's camera part run while a request waits for its scan
sessions:
  max_robots: 16
  max_per_participant: 8         # robot ids one DDS participant may publish for
  probation_s: 10                # when full, a newcomer displaces a session that answered no query
  timeout_s: 60
  ingest_threads: 2              # a robot's scans on one thread, its camera frames on the other
  ingest_queue_per_robot: 32     # a robot publishing faster than integration drops its own oldest
  ingest_queue_per_thread: 64
  max_future_s: 86400            # scans and frames stamped further ahead of the server's clock are refused
  restart_back_s: 10             # a stamp this far before the robot's previous one restarts its session;
                                 # a smaller step back (or a repeated stamp) is refused as BAD_INPUT
verification:                    # registration of the best matches (docs/service.md, issue 14)
  verify_k: 5                    # matches registered per query (0 = off); verified ones move first
  stop_after_verified: 1         # registration (in descriptor order) stops at this many verified; 0 = all
  min_overlap: 0.5               # share of the query's cells that land on the place's
  min_inlier_share: 0.7          # of those, share whose heights agree within 0.3 m
  min_conditioning: 0.02         # both horizontal directions constrained (not a bare corridor)
  max_coarse_shift_m: 1.25       # refinement moved the coarse estimate at most this far
  max_coarse_turn_deg: 5.0
  # min_score: 0.2               # least peak x overlap x inlier share; unset = the model's calibration
security:                        # DDS Security (docs/security.md); needed on any shared network
  enabled: false
  enclave: ""                    # scripts/make-keystore's DIR/enclaves/coral-server
  # identity_ca, certificate, private_key, permissions_ca, governance, permissions: explicit
  # files instead of (or relative to) the enclave; identity_crl: the CA's revocation list
  # (default: the enclave's crl.pem if there is one, made by scripts/make-keystore --revoke)
  admin_subjects: []             # RFC 2253 subjects that may LOAD/SAVE/ADD_CURRENT, e.g.
                                 # ["CN=coral-admin,O=CORAL"]; only with enabled: true
ros2:                            # ROS 2 input mode (docs/ros2.md): robots on rmw_fastrtps, no bridge
  enabled: false
  robots: []                     # ROS 2 namespaces, e.g. [/robot1]; robot id = "robot1"
  topics:                        # relative to each namespace: rt/<ns>/<topic> on the wire
    cloud: points                # sensor_msgs/PointCloud2 in the LiDAR frame
    pose: odom                   # nav_msgs/Odometry (pose_type odometry) or geometry_msgs/PoseStamped
    image: image                 # sensor_msgs/Image
    camera_info: camera_info     # sensor_msgs/CameraInfo of that image
  pose_type: odometry            # odometry | pose_stamped
  sync_tolerance_s: 0.05         # a cloud pairs with the pose and image nearest its stamp within this
  query_period_s: 1.0            # each robot's place is recognised this often (0 = never)
  k: 5                           # matches per query
  T_lidar_camera: {translation_m: [0, 0, 0], rotation_xyzw: [0, 0, 0, 1]}  # camera in the LiDAR frame
  T_base_lidar: {translation_m: [0, 0, 0], rotation_xyzw: [0, 0, 0, 1]}    # LiDAR in the pose's frame
  map_frame: map                 # frame_id of the published rt/<ns>/coral/match_pose
status_period_s: 1.0
warm_up_threads: true            # each ingest and recognition thread works once on a synthetic robot at
                                 # start-up, so no robot's first query pays for it (docs/service.md)
log_level: info
