set terminal pngcairo size 900,800 font 'sans,10'
set datafile commentschars '#'
set output 'sf_order1.png'
set multiplot layout 2,1 title '../shared/data/imudata-adis16405/adis16405_imu1.csv.gz gyro_x_dps - D^1(tau)' noenhanced
set logscale xy
set format y '10^{%L}'
set format x '10^{%L}'
set grid
set key top left
set lmargin 12
set ylabel 'D^1 (rad^2)'
unset xlabel
set size 1,0.62
set origin 0,0.36
plot 'sf_order1.dat' u 1:6:7 w filledcurves lc rgb '#c8d8f0' title 'baseline band (z = 2.58)', 'sf_order1.dat' u 1:5 w l lw 2 lc rgb '#2050a0' title 'baseline', 'sf_order1.dat' u 1:8 w l lw 2 dt 2 lc rgb '#c03020' title 'extended', 'sf_order1.dat' u 1:2:3:4 w yerrorbars pt 7 ps 0.6 lc rgb 'black' title 'measured (68 % CI)'
set size 1,0.36
set origin 0,0
unset logscale y
set logscale y
set format y '%g'
set xlabel 'tau (s)'
set ylabel 'ratio to baseline'
set key off
plot 'sf_order1.dat' u 1:($6/$5):($7/$5) w filledcurves lc rgb '#c8d8f0', 'sf_order1.dat' u 1:($8/$5) w l lw 2 dt 2 lc rgb '#c03020', 'sf_order1.dat' u 1:($2/$5):($3/$5):($4/$5) w yerrorbars pt 7 ps 0.6 lc rgb 'black', 1 w l lc rgb '#2050a0'
unset multiplot
set output 'sf_order2.png'
set multiplot layout 2,1 title '../shared/data/imudata-adis16405/adis16405_imu1.csv.gz gyro_x_dps - D^2(tau)' noenhanced
set logscale xy
set format y '10^{%L}'
set format x '10^{%L}'
set grid
set key top left
set lmargin 12
set ylabel 'D^2 (rad^2)'
unset xlabel
set size 1,0.62
set origin 0,0.36
plot 'sf_order2.dat' u 1:6:7 w filledcurves lc rgb '#c8d8f0' title 'baseline band (z = 2.58)', 'sf_order2.dat' u 1:5 w l lw 2 lc rgb '#2050a0' title 'baseline', 'sf_order2.dat' u 1:8 w l lw 2 dt 2 lc rgb '#c03020' title 'extended', 'sf_order2.dat' u 1:2:3:4 w yerrorbars pt 7 ps 0.6 lc rgb 'black' title 'measured (68 % CI)'
set size 1,0.36
set origin 0,0
unset logscale y
set logscale y
set format y '%g'
set xlabel 'tau (s)'
set ylabel 'ratio to baseline'
set key off
plot 'sf_order2.dat' u 1:($6/$5):($7/$5) w filledcurves lc rgb '#c8d8f0', 'sf_order2.dat' u 1:($8/$5) w l lw 2 dt 2 lc rgb '#c03020', 'sf_order2.dat' u 1:($2/$5):($3/$5):($4/$5) w yerrorbars pt 7 ps 0.6 lc rgb 'black', 1 w l lc rgb '#2050a0'
unset multiplot
set output 'sf_order3.png'
set multiplot layout 2,1 title '../shared/data/imudata-adis16405/adis16405_imu1.csv.gz gyro_x_dps - D^3(tau)' noenhanced
set logscale xy
set format y '10^{%L}'
set format x '10^{%L}'
set grid
set key top left
set lmargin 12
set ylabel 'D^3 (rad^2)'
unset xlabel
set size 1,0.62
set origin 0,0.36
plot 'sf_order3.dat' u 1:6:7 w filledcurves lc rgb '#c8d8f0' title 'baseline band (z = 2.58)', 'sf_order3.dat' u 1:5 w l lw 2 lc rgb '#2050a0' title 'baseline', 'sf_order3.dat' u 1:8 w l lw 2 dt 2 lc rgb '#c03020' title 'extended', 'sf_order3.dat' u 1:2:3:4 w yerrorbars pt 7 ps 0.6 lc rgb 'black' title 'measured (68 % CI)'
set size 1,0.36
set origin 0,0
unset logscale y
set logscale y
set format y '%g'
set xlabel 'tau (s)'
set ylabel 'ratio to baseline'
set key off
plot 'sf_order3.dat' u 1:($6/$5):($7/$5) w filledcurves lc rgb '#c8d8f0', 'sf_order3.dat' u 1:($8/$5) w l lw 2 dt 2 lc rgb '#c03020', 'sf_order3.dat' u 1:($2/$5):($3/$5):($4/$5) w yerrorbars pt 7 ps 0.6 lc rgb 'black', 1 w l lc rgb '#2050a0'
unset multiplot
reset
set terminal pngcairo size 700,450 font 'sans,10'
set output 'loop.png'
set title 'loop error rms: H(s) = s^2 / (s^2 + 2 zeta wn s + wn^2), wn = 2 pi 0.05 Hz, zeta = 0.707' noenhanced
set style fill solid 0.6
set boxwidth 0.6
set ylabel 'rms output error (rad)'
set yrange [0:*]
set grid y
plot 'loop.dat' u 1:3:xtic(2) w boxes lc rgb '#2050a0' notitle
