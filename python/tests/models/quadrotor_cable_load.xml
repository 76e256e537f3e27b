<!-- The acceptance vehicle of slung's load_quadrotor controller on a real physics engine, for
     python/tests/test_mujoco.py (docs/estimation.md, "On a real physics engine (MuJoCo)").

     Vehicle: a rigid body of m = 0.75 kg, J = diag(0.0053, 0.0049, 0.0098) kg m² (principal axes
     along the body axes, the centre of mass at the body's origin), four rotors in X
     configuration at arm 0.17 m, each a site-transmission motor of 0-10 N along the body z axis
     with a yaw moment of 0.016 m per newton (neighbours spinning opposite).
     Cable: 20 capsules of 5 cm, 1 g each (20 g in all), linked by ball joints; the hook (at
     the vehicle's centre of mass) swings freely but for a little damping (2e-4 N m s/rad), the
     19 joints between links carry a bending (and twisting) stiffness of 0.002 N m/rad
     (EI = 1e-4 N m² over 5 cm) and a damping of 2e-4 N m s/rad: the mass and the bending that
     the controller's and the filter's rigid, massless rope lacks. Hook to the load's centre:
     1 m when straight.
     Load: a sphere of m_l = 0.15 kg (radius 3 cm) on a ball joint at its centre (a point mass
     for the cable).
     Sensors at the vehicle's IMU site (its centre of mass, axes along the body's): MuJoCo's
     accelerometer (the specific force in the site frame, +g e3 at rest), gyro, framepos and
     framequat. Their `noise` attributes are the standard deviations the test draws its seeded
     noise with: MuJoCo stores them (mjModel.sensor_noise) but has not added noise itself since
     3.1.4. framequat's is 0.5 degrees per axis (in radians), a rotation noise. The numerics
     under <custom> are the sensors' rates and the fix's latency.
     Contacts are off (nothing to touch), gravity 9.81 m/s², timestep 1 ms, implicitfast (the
     joints' damping implicit). -->
<mujoco model="quadrotor_cable_load">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="implicitfast">
    <flag contact="disable"/>
  </option>
  <custom>
    <numeric name="imu_rate_hz" data="500"/>
    <numeric name="position_rate_hz" data="100"/>
    <numeric name="position_latency_s" data="0.01"/>
  </custom>
  <default>
    <default class="link">
      <joint type="ball" stiffness="0.002" damping="0.0002"/>
      <geom type="capsule" size="0.003" fromto="0 0 0 0 0 -0.05" mass="0.001" rgba="0.8 0.7 0.3 1"/>
    </default>
    <default class="rotor">
      <geom type="cylinder" size="0.06 0.005" mass="0" rgba="0.3 0.3 0.3 0.5"/>
    </default>
  </default>
  <worldbody>
    <!-- On the circle's start point: the load at (1, 0, 2), the vehicle 1 m above it. -->
    <body name="vehicle" pos="1 0 3">
      <freejoint name="vehicle"/>
      <inertial pos="0 0 0" mass="0.75" diaginertia="0.0053 0.0049 0.0098"/>
      <geom name="frame" type="box" size="0.04 0.04 0.015" mass="0" rgba="0.2 0.4 0.8 1"/>
      <geom type="capsule" fromto="-0.1202 -0.1202 0 0.1202 0.1202 0" size="0.008" mass="0"/>
      <geom type="capsule" fromto="-0.1202 0.1202 0 0.1202 -0.1202 0" size="0.008" mass="0"/>
      <site name="imu" pos="0 0 0"/>
      <!-- Front-left, rear-left, rear-right, front-right (0.17/sqrt 2 = 0.1202 m from each axis);
           gear: 1 N along z and +-0.016 N m about z per unit of ctrl (N). -->
      <site name="rotor0" pos=" 0.1202  0.1202 0.02"/>
      <site name="rotor1" pos="-0.1202  0.1202 0.02"/>
      <site name="rotor2" pos="-0.1202 -0.1202 0.02"/>
      <site name="rotor3" pos=" 0.1202 -0.1202 0.02"/>
      <geom class="rotor" pos=" 0.1202  0.1202 0.02"/>
      <geom class="rotor" pos="-0.1202  0.1202 0.02"/>
      <geom class="rotor" pos="-0.1202 -0.1202 0.02"/>
      <geom class="rotor" pos=" 0.1202 -0.1202 0.02"/>
      <site name="hook" pos="0 0 0"/>
            <body name="link0" pos="0 0 0">
                <joint name="hook" class="link" stiffness="0" damping="0.0002"/>
                <geom class="link"/>
                <body name="link1" pos="0 0 -0.05">
                    <joint name="bend1" class="link"/>
                    <geom class="link"/>
                    <body name="link2" pos="0 0 -0.05">
                        <joint name="bend2" class="link"/>
                        <geom class="link"/>
                        <body name="link3" pos="0 0 -0.05">
                            <joint name="bend3" class="link"/>
                            <geom class="link"/>
                            <body name="link4" pos="0 0 -0.05">
                                <joint name="bend4" class="link"/>
                                <geom class="link"/>
                                <body name="link5" pos="0 0 -0.05">
                                    <joint name="bend5" class="link"/>
                                    <geom class="link"/>
                                    <body name="link6" pos="0 0 -0.05">
                                        <joint name="bend6" class="link"/>
                                        <geom class="link"/>
                                        <body name="link7" pos="0 0 -0.05">
                                            <joint name="bend7" class="link"/>
                                            <geom class="link"/>
                                            <body name="link8" pos="0 0 -0.05">
                                                <joint name="bend8" class="link"/>
                                                <geom class="link"/>
                                                <body name="link9" pos="0 0 -0.05">
                                                    <joint name="bend9" class="link"/>
                                                    <geom class="link"/>
                                                    <body name="link10" pos="0 0 -0.05">
                                                        <joint name="bend10" class="link"/>
                                                        <geom class="link"/>
                                                        <body name="link11" pos="0 0 -0.05">
                                                            <joint name="bend11" class="link"/>
                                                            <geom class="link"/>
                                                            <body name="link12" pos="0 0 -0.05">
                                                                <joint name="bend12" class="link"/>
                                                                <geom class="link"/>
                                                                <body name="link13" pos="0 0 -0.05">
                                                                    <joint name="bend13" class="link"/>
                                                                    <geom class="link"/>
                                                                    <body name="link14" pos="0 0 -0.05">
                                                                        <joint name="bend14" class="link"/>
                                                                        <geom class="link"/>
                                                                        <body name="link15" pos="0 0 -0.05">
                                                                            <joint name="bend15" class="link"/>
                                                                            <geom class="link"/>
                                                                            <body name="link16" pos="0 0 -0.05">
                                                                                <joint name="bend16" class="link"/>
                                                                                <geom class="link"/>
                                                                                <body name="link17" pos="0 0 -0.05">
                                                                                    <joint name="bend17" class="link"/>
                                                                                    <geom class="link"/>
                                                                                    <body name="link18" pos="0 0 -0.05">
                                                                                        <joint name="bend18" class="link"/>
                                                                                        <geom class="link"/>
                                                                                        <body name="link19" pos="0 0 -0.05">
                                                                                            <joint name="bend19" class="link"/>
                                                                                            <geom class="link"/>
                                                                                            <body name="load" pos="0 0 -0.05">
                                                                                                <joint name="load" type="ball" damping="0"/>
                                                                                                <geom name="load" type="sphere" size="0.03" mass="0.15" rgba="0.8 0.2 0.2 1"/>
                                                                                                <site name="load" pos="0 0 0"/>
                                                                                            </body>
                                                                                        </body>
                                                                                    </body>
                                                                                </body>
                                                                            </body>
                                                                        </body>
                                                                    </body>
                                                                </body>
                                                            </body>
                                                        </body>
                                                    </body>
                                                </body>
                                            </body>
                                        </body>
                                    </body>
                                </body>
                            </body>
                        </body>
                    </body>
                </body>
            </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="rotor0" site="rotor0" gear="0 0 1 0 0  0.016" ctrlrange="0 10"/>
    <motor name="rotor1" site="rotor1" gear="0 0 1 0 0 -0.016" ctrlrange="0 10"/>
    <motor name="rotor2" site="rotor2" gear="0 0 1 0 0  0.016" ctrlrange="0 10"/>
    <motor name="rotor3" site="rotor3" gear="0 0 1 0 0 -0.016" ctrlrange="0 10"/>
  </actuator>
  <sensor>
    <accelerometer name="accelerometer" site="imu" noise="0.05"/>
    <gyro name="gyro" site="imu" noise="0.003"/>
    <framepos name="position" objtype="site" objname="imu" noise="0.001"/>
    <framequat name="attitude" objtype="site" objname="imu" noise="0.0087266"/>
  </sensor>
</mujoco>
